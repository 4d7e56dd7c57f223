"""EEG stage: BIDS reading and preprocessing (bad channels, line noise, ICA + ICLabel)."""
