"""The closed loop with neural feedback: intent → EEG trial → keyword → clip → robot → verdict.

* :mod:`~e2h.closedloop.trials` — the subject model: held-out EEG trials of an intent, as the
  decoder's out-of-fold probabilities (a trial the decoder never trained on);
* :mod:`~e2h.closedloop.strategies` — how the next keyword is chosen after a rejection
  (``naive``: independent attempts, as the paper; ``feedback_aware``: rejected keywords are
  down-weighted and evidence accumulates across attempts);
* :mod:`~e2h.closedloop.executions` — what the robot does with a keyword: generated clips
  executed by the control policy in MuJoCo and rated by the motion judge, measured once per
  clip × rollout and sampled by the episodes;
* :mod:`~e2h.closedloop.episode` — one intent until success or the time budget runs out;
* :mod:`~e2h.closedloop.metrics` — success within the budget, attempts, time to success,
  success vs budget, failure causes.
"""
