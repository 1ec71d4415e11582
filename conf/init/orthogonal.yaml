# Orthogonal (Saxe et al.): g * a random orthogonal matrix, g = the activation's gain; zero biases.
# Output layers: linear gain 1 times the per-role scale below.
name: orthogonal
policy_head_scale: 1.0
value_head_scale: 1.0
