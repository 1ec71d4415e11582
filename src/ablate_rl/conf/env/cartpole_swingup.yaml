name: cartpole_swingup
