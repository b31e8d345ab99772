"""Agents measured against the exact optimum (fggrl.optimum) on the fggrl environments.

- ``tabular``: Q-learning and SARSA with masked epsilon-greedy action selection;
- ``random_agent``: a uniform choice within the mask, the floor;
- ``fggrl_agent``: FGGRL itself (the paper's learner), run through one adapter, and its ablation of
  section 3.2 under the legal action set;
- ``ppo``: masked PPO from sb3-contrib (a per-leg or a flat head), the optional extra ``fggrl[agents]``;
- ``metrics``: what a run is judged by (regret in margin, share at or above 7 cm, return, falls, steps
  to a stable cycle, section 6's criterion), intervals that keep their bounds, paired differences;
- ``evaluation``: final policies evaluated apart, learning frozen, from stated starts and seeds;
- ``benchmark``: every agent over seeds and both action sets on the same tasks and budgets.
"""
