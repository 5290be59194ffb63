"""The optimal-control problem of one boundary point (thesis Eq. 3.3-3.4) and its transcription."""
