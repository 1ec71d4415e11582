# Welford running mean/std of observations, updated from training transitions only.
name: obs
clip: 10.0      # normalised observations are clipped to [-clip, clip]
eps: 1.0e-8     # added to the variance before the square root
