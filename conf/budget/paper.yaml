# @package _global_
# budget=paper (the default): each study file's own grid — the paper's 6 tasks x 10 seeds x 1M steps.
