name: cartpole_balance
