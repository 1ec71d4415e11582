name: none
clip: 10.0
eps: 1.0e-8
