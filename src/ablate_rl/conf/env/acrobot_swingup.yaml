name: acrobot_swingup
