# He/Kaiming normal: N(0, g^2/fan_in), g = the activation's gain (sqrt(2) ReLU, 5/3 tanh); zero biases.
# Output layers: linear gain 1 times the per-role scale below.
name: kaiming
policy_head_scale: 1.0
value_head_scale: 1.0
