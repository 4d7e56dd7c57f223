"""Human motion: sources and readers (AMASS/BVH), the library, retargeting to the robot
(:mod:`.retarget`), keyword → motion generation (:mod:`.generate`) and the motion judge
(:mod:`.judge`).

Light on purpose (it imports nothing): :mod:`.sources` and :mod:`.settings` are imported when
Snakemake builds the DAG. Inside the stage, ``generate`` may use ``retarget`` and ``judge``;
``judge`` and ``retarget`` use neither of the others.
"""
