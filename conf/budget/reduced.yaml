# @package _global_
# budget=reduced: every study at the budget of conf/budget_study/reduced_<study>.yaml (5 seeds, two
# tasks, fewer steps; docs/reproduction.md), into runs_reduced/: beside runs/, so its results never
# mix with paper-budget runs (`make figures` reads runs/; `make figures RUNS=runs_reduced` this one).
run_root: runs_reduced
