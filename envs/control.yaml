# Conda environment for the control and closed-loop stages (MuJoCo env, AMP/PPO).
# Pins must equal pyproject.toml's (tests/test_envs.py checks). e2h itself is installed
# from the repository; conda runs pip from this file's folder, hence `..`.
name: e2h-control
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pip:
      - torch==2.13.0
      - mujoco==4.0.1
      - gymnasium==1.4.0
      - stable-baselines3==2.9.2
      - pin==4.1.0
      - numpy==2.4.6
      - scipy==1.17.1
      - pandas==3.1.2
      - matplotlib==3.11.2
      - mlflow==3.18.0
      - pyyaml==6.0.4
      - jsonschema==4.26.0
      - -e ..
