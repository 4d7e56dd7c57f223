"""The live stage: EEG over LSL → online decoding → generated motion → the robot in MuJoCo, in
real time, with feedback on a page served on loopback (top layer, beside the report)."""
