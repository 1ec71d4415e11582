# PyTorch's default: weights and biases ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)) (the paper's PPO/TRPO tables).
name: default
policy_head_scale: 1.0
value_head_scale: 1.0
