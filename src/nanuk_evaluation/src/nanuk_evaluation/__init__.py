"""nanuk_evaluation: the evaluation protocol (docs/evaluation.md) behind scripts/evaluate.

Modules:
  evaluation    one trial: terrain file, roslaunch sim_stack.launch on its own master, recorder, score
  metrics       the trial metrics from ground truth (outcomes: nanuk_sim.outcomes)
  report        the table (paper's layout, intervals), trials.csv, summary.json; rescore / compare
  report_plots  trajectories, slope profile, obstacle heights, per terrain
  dispatch      trials on Dask distributed
"""
