# Figure and table recipes: one entry per figure/table of the paper (Rao et al., "How to make
# Deep RL work in Practice"), built by `python -m ablate_rl.analysis report runs --out figures`.
# Format: docs/analysis.md. An entry with a list of kinds expands to `<name>_<kind>` recipes.
# Arm labels: the value of the study's varying factor (`naive`, `obs`, `lrs+an`), or
# `key=value, key=value` when several factors vary (see docs/analysis.md).
defaults:
  facets: env
  hue: arm
  last_k: 3            # "final" = the mean of the last 3 evaluations, in every study (scores.FINAL_LAST_K)

recipes:
  # Initialisation (Section 4.1)
  - name: td3_init
    kind: [curves, effects, aggregate]
    study: td3_init
    title: TD3 under LeCun, Kaiming and Orthogonal initialisation (Fig. TD3Init)
    arms: [naive, kaiming, orthogonal]
    labels: {naive: LeCun (naive)}
    baseline: {init: orthogonal}
  - name: sac_init
    kind: [curves, effects, aggregate]
    study: sac_init
    title: SAC under LeCun, Kaiming and Orthogonal initialisation (Fig. SACInit)
    arms: [naive, kaiming, orthogonal]
    labels: {naive: LeCun (naive)}
    baseline: {init: orthogonal}
  - name: trpo_init
    kind: [curves, effects, aggregate]
    study: trpo_init
    title: TRPO under LeCun, Xavier and Orthogonal initialisation (Fig. TRPOInit)
    arms: [naive, xavier, orthogonal]
    labels: {naive: LeCun (naive)}
    baseline: {init: orthogonal}
  - name: td3_warmstart
    kind: [curves, effects, aggregate]
    study: td3_warmstart
    title: TD3 with a uniform-action warm start vs LeCun and Orthogonal (Fig. TD3LateStart)
    baseline: {init: orthogonal, algo.warmup_steps: "0"}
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
    title: TRPO with normalised vs regular input states (Fig. TRPONorm)
    arms: [none, obs]
    labels: {none: regular inputs, obs: normalised inputs}
    baseline: {normalization: none}
  - name: td3_norm
    kind: [curves, effects, aggregate]
    study: td3_norm
    title: TD3 with normalised vs regular input states (Fig. TD3Norm)
    arms: [none, obs]
    labels: {none: regular inputs, obs: normalised inputs}
    baseline: {normalization: none}
  - name: sac_norm
    kind: [curves, effects, aggregate]
    study: sac_norm
    title: SAC with normalised vs regular input states (Section 4.2, text)
    arms: [none, obs]
    labels: {none: regular inputs, obs: normalised inputs}
    baseline: {normalization: none}

  # Adaptive learning techniques on PPO (Section 4.3)
  - name: ppo_adaptive
    kind: [curves, kl, effects, aggregate]
    study: ppo_adaptive
    title: PPO vanilla, with LRS, AN and LRS+AN (Figs. adaptive0 and adaptive1KL)
    arms: [none, lrs, an, lrs+an]
    labels: {none: vanilla, lrs: LRS, an: AN, lrs+an: LRS+AN}
    baseline: {adaptive: none}
  - name: ppo_adaptive_extra
    kind: [curves, kl, effects, aggregate]
    study: ppo_adaptive_extra
    title: PPO with LRS+AN and one more technique (Figs. adaptive2 and adaptive2KL)
    arms: [none, lrs+an, lrs+an+kl_cutoff, lrs+an+kl_stop, lrs+an+grad_clip]
    labels: {none: vanilla, lrs+an: LRS+AN, lrs+an+kl_cutoff: + KL-cutoff, lrs+an+kl_stop: + KL-stopping, lrs+an+grad_clip: + grad clipping}
    baseline: {adaptive: lrs+an}

  # Beyond the paper: details added through the technique registry (docs/extending.md)
  - name: ppo_new_details
    kind: [curves, kl, effects, aggregate]
    study: ppo_new_details
    title: PPO with LRS+AN and one of value clipping, reward scaling
    arms: [lrs+an, lrs+an+value_clip, lrs+an+reward_scale]
    labels: {lrs+an: LRS+AN, lrs+an+value_clip: + value clipping, lrs+an+reward_scale: + reward scaling}
    baseline: {adaptive: lrs+an}
  - name: td3_layer_norm
    kind: [curves, effects, aggregate]
    study: td3_layer_norm
    title: TD3 with and without layer normalisation in the critics
    arms: [none, critic_layer_norm]
    labels: {none: plain critics, critic_layer_norm: layer-normalised critics}
    baseline: {adaptive: none}

  # Beyond the paper: bfloat16 hidden layers for TD3 and SAC (docs/performance.md, "bfloat16")
  - name: precision_td3
    kind: [curves, effects, aggregate]
    study: precision_td3_sac
    title: TD3 with float32 and bfloat16 hidden layers
    arms: ["algo=td3, algo.precision=float32", "algo=td3, algo.precision=bfloat16"]
    labels: {"algo=td3, algo.precision=float32": float32, "algo=td3, algo.precision=bfloat16": bfloat16}
    baseline: {algo: td3, algo.precision: float32}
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
    title: "Demo: PPO LRS+AN with and without KL-cutoff"
    arms: [lrs+an, lrs+an+kl_cutoff]
    labels: {lrs+an: LRS+AN, lrs+an+kl_cutoff: LRS+AN+KL-cutoff}
    baseline: {adaptive: lrs+an}
