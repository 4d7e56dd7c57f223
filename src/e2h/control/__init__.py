"""Whole-body control of the robot in MuJoCo: the gymnasium env, rewards, AMP on SB3 PPO,
dynamically feasible references, the pinocchio physics check, training, evaluation, rendering.

Layout (one job per module, after amp-rsl-rl): :mod:`~e2h.control.robot` (the simulated robot and
its indices), :mod:`~e2h.control.reference` (robot clips at the policy rate), :mod:`~.env`,
:mod:`~.rewards`, :mod:`~.amp` (discriminator, replay buffer, the PPO subclass),
:mod:`~.expert` (expert transitions), :mod:`~.feasibility` (the PHC-like step),
:mod:`~.physics_check` (pinocchio), :mod:`~.train`, :mod:`~.evaluate`, :mod:`~.render`,
:mod:`~.commands` (the ``e2h`` commands).
"""
