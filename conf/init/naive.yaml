# The paper's "LeCun" (the authors' code calls it naive): weights ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in))
# for every layer, zero biases (the paper's PPO/TRPO tables; `default` differs only in its biases).
# Output layers: those weights times the per-role scale below.
name: naive
policy_head_scale: 1.0
value_head_scale: 1.0
