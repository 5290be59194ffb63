"""FSR limits as published and as fitted: thesis tables (Eq. 3.5-3.6), literature, fits."""
