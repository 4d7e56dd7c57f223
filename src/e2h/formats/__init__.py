"""Data formats shared across stages (bottom layer): the SMPL skeleton and the human motion clip.

They sit below every stage because the synthetic generator writes them and the motion stage reads
them; the robot clip is the robot's own format (:mod:`e2h.robot.clip`).
"""
