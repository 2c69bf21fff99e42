"""Reference tables shipped with the package (Ghia, Ghia & Shin 1982 cavity centrelines)."""
