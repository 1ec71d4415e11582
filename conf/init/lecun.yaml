# LeCun normal: N(0, 1/fan_in) for every layer; zero biases.
# Output layers: linear gain 1 times the per-role scale below.
name: lecun
policy_head_scale: 1.0
value_head_scale: 1.0
