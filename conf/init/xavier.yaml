# Glorot/Xavier uniform: U(+-g*sqrt(6/(fan_in+fan_out))), g = the activation's gain; zero biases.
# Output layers: linear gain 1 times the per-role scale below.
name: xavier
policy_head_scale: 1.0
value_head_scale: 1.0
