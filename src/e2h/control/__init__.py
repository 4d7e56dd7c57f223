"""Whole-body control of the robot in MuJoCo: the gymnasium env, rewards, AMP on SB3 PPO,
dynamically feasible references, the physics check (contact QP), training, evaluation, rendering.

Layout (one job per module, after amp-rsl-rl): :mod:`~e2h.control.settings` (the ``control``
config section), :mod:`~.clips` (which policy runs on which clips; read at DAG build),
:mod:`~.reference` (robot clips at the policy rate), :mod:`~.state` (features of a simulated
state), :mod:`~.observation` (the observation layout and reference rows), :mod:`~.falls`,
:mod:`~.env`, :mod:`~.rewards`, :mod:`~.amp` (discriminator, replay buffer, the PPO subclass),
:mod:`~.expert` (expert transitions), :mod:`~.feasibility` (the PHC-like step),
:mod:`~.physics_check` (with :mod:`~.contact_qp`; validated by :mod:`~.validation`),
:mod:`~.train`, :mod:`~.policy` (loading a trained policy),
:mod:`~.release`, :mod:`~.evaluate`, :mod:`~.render`, :mod:`~.tables`, :mod:`~.commands` (the
``e2h control`` commands). The robot itself is :class:`e2h.robot.model.RobotModel`.
"""
