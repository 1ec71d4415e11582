# Figure and table recipes: one entry per figure/table of the paper (Rao et al., "How to make
# Deep RL work in Practice"), built by `python -m ablate_rl.analysis report runs --out figures`.
# Format: docs/analysis.md. An entry with a list of kinds expands to `<name>_<kind>` recipes.
# Arm labels: the value of the study's varying factor (`naive`, `obs`, `lrs+an`), or
# `key=value, key=value` when several factors vary (see docs/analysis.md).
# A recipe's title and baseline are its study's (sweep_info of sweeps/<study>.yaml) unless it
# states its own.
defaults:
  facets: env
  hue: arm
  last_k: 3            # "final" = the mean of the last 3 evaluations, in every study (scores.FINAL_LAST_K)

recipes:
  # Initialisation (Section 4.1)
  - name: td3_init
    kind: [curves, effects, aggregate]
    study: td3_init
    arms: [naive, kaiming, orthogonal]
    labels: {naive: LeCun (naive)}
  - name: sac_init
    kind: [curves, effects, aggregate]
    study: sac_init
    arms: [naive, kaiming, orthogonal]
    labels: {naive: LeCun (naive)}
  - name: trpo_init
    kind: [curves, effects, aggregate]
    study: trpo_init
    arms: [naive, xavier, orthogonal]
    labels: {naive: LeCun (naive)}
  - name: td3_warmstart
    kind: [curves, effects, aggregate]
    study: td3_warmstart
    labels:
      "algo.warmup_steps=0, init=naive": LeCun (naive)
      "algo.warmup_steps=10000, init=naive": LeCun + 10k warm start
      "algo.warmup_steps=0, init=orthogonal": orthogonal
      "algo.warmup_steps=10000, init=orthogonal": orthogonal + 10k warm start
  - name: initdist
    kind: initdist
    title: Initial action distribution under each initialisation scheme (Fig. histInit)
    data: [data/initdist_td3.csv, data/initdist_sac.csv, data/initdist_trpo.csv]  # in the output folder

  # Input normalisation (Section 4.2)
  - name: trpo_norm
    kind: [curves, effects, aggregate]
    study: trpo_norm
    arms: [none, obs]
    labels: {none: regular inputs, obs: normalised inputs}
  - name: td3_norm
    kind: [curves, effects, aggregate]
    study: td3_norm
    arms: [none, obs]
    labels: {none: regular inputs, obs: normalised inputs}
  - name: sac_norm
    kind: [curves, effects, aggregate]
    study: sac_norm
    arms: [none, obs]
    labels: {none: regular inputs, obs: normalised inputs}

  # Adaptive learning techniques on PPO (Section 4.3)
  - name: ppo_adaptive
    kind: [curves, kl, effects, aggregate]
    study: ppo_adaptive
    arms: [none, lrs, an, lrs+an]
    labels: {none: vanilla, lrs: LRS, an: AN, lrs+an: LRS+AN}
  - name: ppo_adaptive_extra
    kind: [curves, kl, effects, aggregate]
    study: ppo_adaptive_extra
    arms: [none, lrs+an, lrs+an+kl_cutoff, lrs+an+kl_stop, lrs+an+grad_clip]
    labels: {none: vanilla, lrs+an: LRS+AN, lrs+an+kl_cutoff: + KL-cutoff, lrs+an+kl_stop: + KL-stopping, lrs+an+grad_clip: + grad clipping}

  # Beyond the paper: details added through the technique registry (docs/extending.md)
  - name: ppo_new_details
    kind: [curves, kl, effects, aggregate]
    study: ppo_new_details
    arms: [lrs+an, lrs+an+value_clip, lrs+an+reward_scale]
    labels: {lrs+an: LRS+AN, lrs+an+value_clip: + value clipping, lrs+an+reward_scale: + reward scaling}
  - name: td3_layer_norm
    kind: [curves, effects, aggregate]
    study: td3_layer_norm
    arms: [none, critic_layer_norm]
    labels: {none: plain critics, critic_layer_norm: layer-normalised critics}

  # Beyond the paper: bfloat16 hidden layers for TD3 and SAC (docs/performance.md, "bfloat16")
  - name: precision_td3
    kind: [curves, effects, aggregate]
    study: precision_td3_sac
    title: TD3 with float32 and bfloat16 hidden layers
    arms: ["algo=td3, algo.precision=float32", "algo=td3, algo.precision=bfloat16"]
    labels: {"algo=td3, algo.precision=float32": float32, "algo=td3, algo.precision=bfloat16": bfloat16}
  - name: precision_sac
    kind: [curves, effects, aggregate]
    study: precision_td3_sac
    title: SAC with float32 and bfloat16 hidden layers
    arms: ["algo=sac, algo.precision=float32", "algo=sac, algo.precision=bfloat16"]
    labels: {"algo=sac, algo.precision=float32": float32, "algo=sac, algo.precision=bfloat16": bfloat16}
    baseline: {algo: sac, algo.precision: float32}

  # The demo study (`make demo`): PPO on cartpole_balance, 3 seeds
  - name: demo
    kind: [curves, kl, effects, aggregate]
    study: demo
    arms: [lrs+an, lrs+an+kl_cutoff]
    labels: {lrs+an: LRS+AN, lrs+an+kl_cutoff: LRS+AN+KL-cutoff}
