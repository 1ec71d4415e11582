# Every claim of the paper's §4 (Experimental Analysis), §5 (Discussion and Conclusion) and
# appendix as a testable contrast, evaluated by `python -m ablate_rl.analysis report` into
# claims.md / claims.csv. Format and verdict rules: docs/analysis.md ("Claims and verdicts").
# Sections are numbered as the sweeps are (§4 = Experimental Analysis, §5 = Discussion).
# Arms are the labels of sweeps/*.yaml (`naive`, `obs`, `lrs+an`) or {factor: value} mappings;
# the paper's "LeCun" is the authors' `naive` scheme (docs/techniques.md), so claims about LeCun
# keep the paper's name in their ids and quotes and contrast the `naive` arm;
# `b` may be a number (a one-sample contrast). Tasks: `all` (every task both arms have) or a list.
defaults:
  alpha: 0.05
  power: 0.8
  kl_threshold: 0.01          # the paper's desired KL (PPO's max KL 0.01)
  min_effect:                 # minimum effects of interest (a priori power; equivalence margins)
    final: 50.0               # return points: 5% of the dm_control range [0, 1000]
    auc: 50.0
    auc_spread: 25.0          # mean absolute deviation of the AUC around the arm's median
    kl_mean: 0.005            # half the KL threshold
    kl_above: 0.1             # share of updates above the threshold
    kl_peak: 0.05             # the run's largest KL per update

claims:
  # --- §4.1 the initial action distribution (Fig. histInit; initdist CSVs, no training) ------
  - id: initdist.td3.kaiming_spreads_more_than_orthogonal
    section: §4.1 (Fig. histInit)
    quote: &spread "It shows that the mean spread increases with the different initializations, starting with the LeCun and reaching its maximum with Xavier/Kaiming initialization."
    algo: td3
    metric: action_sd
    a: kaiming
    b: orthogonal
    expect: greater
  - id: initdist.td3.orthogonal_spreads_more_than_lecun
    section: §4.1 (Fig. histInit)
    quote: *spread
    algo: td3
    metric: action_sd
    a: orthogonal
    b: naive
    expect: greater
  - id: initdist.sac.kaiming_spreads_more_than_orthogonal
    section: §4.1 (Fig. histInit)
    quote: *spread
    algo: sac
    metric: action_sd
    a: kaiming
    b: orthogonal
    expect: greater
  - id: initdist.sac.orthogonal_spreads_more_than_lecun
    section: §4.1 (Fig. histInit)
    quote: *spread
    algo: sac
    metric: action_sd
    a: orthogonal
    b: naive
    expect: greater
  - id: initdist.trpo.xavier_spreads_more_than_orthogonal
    section: §4.1 (Fig. histInit)
    quote: *spread
    algo: trpo
    metric: action_sd
    a: xavier
    b: orthogonal
    expect: greater
  - id: initdist.trpo.lecun_spreads_least
    section: §4.1 (Fig. histInit)
    quote: &trpomeans "The initialization scheme that provides the least amount of spread to the means is LeCun."
    algo: trpo
    metric: mean_action_sd
    a: naive
    b: orthogonal
    expect: less
  - id: initdist.trpo.lecun_spreads_means_less_than_xavier
    section: §4.1, App. A
    quote: *trpomeans
    algo: trpo
    metric: mean_action_sd
    a: naive
    b: xavier
    expect: less
  - id: initdist.trpo.lecun_less_mass_at_edges_than_orthogonal
    section: §4.1, App. A
    quote: &trpomass "Due to the high standard deviation at the start of training and the unbounded policy, most of the probability density is focused on the edges. The smaller the estimated means' variation, the smaller the overall variance of the initial action distribution will be. This, in turn, leads to more probability density for the actions in the center of the distribution."
    algo: trpo
    metric: mass_at_limits
    a: naive
    b: orthogonal
    expect: less
  - id: initdist.trpo.lecun_less_mass_at_edges_than_xavier
    section: §4.1, App. A
    quote: *trpomass
    algo: trpo
    metric: mass_at_limits
    a: naive
    b: xavier
    expect: less
  - id: initdist.sac.kaiming_more_mass_at_edges_than_lecun
    section: §4.1
    quote: &sacmass "The initial action distribution of SAC's stochastic policy is close to uniform. Only the Kaiming initialized version has more probability mass at the edges."
    algo: sac
    metric: mass_at_limits
    a: kaiming
    b: naive
    expect: greater
  - id: initdist.sac.kaiming_more_mass_at_edges_than_orthogonal
    section: §4.1
    quote: *sacmass
    algo: sac
    metric: mass_at_limits
    a: kaiming
    b: orthogonal
    expect: greater

  # --- §4.1 TD3 initialisation (Fig. TD3Init) -------------------------------------------------
  - id: td3_init.orthogonal_beats_lecun.final
    section: §4.1 (Fig. TD3Init)
    quote: &td3orth "Orthogonal initialization outperforms all other schemes in terms of learning speed and final performance."
    study: td3_init
    a: orthogonal
    b: naive
    metric: final
    expect: greater
  - id: td3_init.orthogonal_beats_kaiming.final
    section: §4.1 (Fig. TD3Init)
    quote: *td3orth
    study: td3_init
    a: orthogonal
    b: kaiming
    metric: final
    expect: greater
  - id: td3_init.orthogonal_beats_lecun.auc
    section: §4.1 (Fig. TD3Init)
    quote: *td3orth
    study: td3_init
    a: orthogonal
    b: naive
    metric: auc
    expect: greater
  - id: td3_init.orthogonal_beats_kaiming.auc
    section: §4.1 (Fig. TD3Init)
    quote: *td3orth
    study: td3_init
    a: orthogonal
    b: kaiming
    metric: auc
    expect: greater
  - id: td3_init.kaiming_as_good_in_complex_tasks.final
    section: §4.1 (Fig. TD3Init)
    quote: &kaiming "In more complex environments, Kaiming initialization only slows down the convergence, but the final performance is almost as good as with Orthogonal initialization."
    study: td3_init
    a: kaiming
    b: orthogonal
    metric: final
    expect: equivalent
    tasks: [acrobot_swingup, cheetah_run, hopper_hop, walker_run]
  - id: td3_init.kaiming_slower_in_complex_tasks.auc
    section: §4.1 (Fig. TD3Init)
    quote: *kaiming
    study: td3_init
    a: kaiming
    b: orthogonal
    metric: auc
    expect: less
    tasks: [acrobot_swingup, cheetah_run, hopper_hop, walker_run]
  - id: td3_init.kaiming_worse_on_cartpole.final
    section: §4.1 (Fig. TD3Init)
    quote: "In the cartpole environment, the final performance is significantly worse. This drop in performance is due to some of the runs using the Kaiming method, not resulting in any learning."
    study: td3_init
    a: kaiming
    b: orthogonal
    metric: final
    expect: less
    tasks: [cartpole_balance, cartpole_swingup]
  - id: td3_init.kaiming_unreliable_on_cartpole.auc_spread
    section: §4.1 (Fig. TD3Init)
    quote: "This drop in performance is due to some of the runs using the Kaiming method, not resulting in any learning."
    study: td3_init
    a: kaiming
    b: orthogonal
    metric: auc_spread
    expect: greater
    tasks: [cartpole_balance, cartpole_swingup]
    note: Some runs learning and some not shows as a wider across-seed spread of the AUC (Brown-Forsythe).

  # --- §4.1 TD3 warm start (Fig. TD3LateStart) ------------------------------------------------
  - id: td3_warmstart.warmstart_improves_lecun.final
    section: §4.1 (Fig. TD3LateStart)
    quote: &warm "This increases the performance and learning speed in our experiments but does not achieve similar performance levels as TD3 with orthogonal initialization."
    study: td3_warmstart
    a: {init: naive, algo.warmup_steps: 10000}
    b: {init: naive, algo.warmup_steps: 0}
    metric: final
    expect: greater
  - id: td3_warmstart.warmstart_improves_lecun.auc
    section: §4.1 (Fig. TD3LateStart)
    quote: *warm
    study: td3_warmstart
    a: {init: naive, algo.warmup_steps: 10000}
    b: {init: naive, algo.warmup_steps: 0}
    metric: auc
    expect: greater
  - id: td3_warmstart.warmstart_below_orthogonal.final
    section: §4.1 (Fig. TD3LateStart)
    quote: "The proposed technique claims to remove the dependency on the initial policy parameters. If this was the case, it should perform at least as good as the best initialization scheme. [...] does not achieve similar performance levels as TD3 with orthogonal initialization."
    study: td3_warmstart
    a: {init: naive, algo.warmup_steps: 10000}
    b: {init: orthogonal, algo.warmup_steps: 0}
    metric: final
    expect: less

  # --- §4.1 SAC initialisation (Fig. SACInit) -------------------------------------------------
  - id: sac_init.kaiming_below_orthogonal.final
    section: §4.1 (Fig. SACInit)
    quote: &sackaiming "This concentration of probability mass results in a downgrade of learning speed and the final performance shown in figure SACInit."
    study: sac_init
    a: kaiming
    b: orthogonal
    metric: final
    expect: less
  - id: sac_init.kaiming_below_lecun.final
    section: §4.1 (Fig. SACInit)
    quote: *sackaiming
    study: sac_init
    a: kaiming
    b: naive
    metric: final
    expect: less
  - id: sac_init.kaiming_below_orthogonal.auc
    section: §4.1 (Fig. SACInit)
    quote: *sackaiming
    study: sac_init
    a: kaiming
    b: orthogonal
    metric: auc
    expect: less
  - id: sac_init.kaiming_below_lecun.auc
    section: §4.1 (Fig. SACInit)
    quote: *sackaiming
    study: sac_init
    a: kaiming
    b: naive
    metric: auc
    expect: less
  - id: sac_init.lecun_like_orthogonal.final
    section: §4.1 (Fig. SACInit)
    quote: &saclike "The similar action distributions under LeCun and Orthogonal initialization result in almost identical learning behavior for all environments."
    study: sac_init
    a: naive
    b: orthogonal
    metric: final
    expect: equivalent
  - id: sac_init.lecun_like_orthogonal.auc
    section: §4.1 (Fig. SACInit)
    quote: *saclike
    study: sac_init
    a: naive
    b: orthogonal
    metric: auc
    expect: equivalent

  # --- §4.1 / App. A TRPO initialisation (Fig. TRPOInit) --------------------------------------
  - id: trpo_init.lecun_slightly_above_orthogonal.final
    section: §4.1, App. A (Fig. TRPOInit)
    quote: &trpolecun "The performance of this initialization scheme is slightly better than that of Xavier and Orthogonal initialization. However, we do not observe a statistically significant effect, and experiments with more samples need to be conducted for confirmation."
    study: trpo_init
    a: naive
    b: orthogonal
    metric: final
    expect: not_less
    note: '"slightly better [...] not statistically significant": LeCun at least as good (non-inferiority), not a significant gain.'
  - id: trpo_init.lecun_slightly_above_xavier.final
    section: §4.1, App. A (Fig. TRPOInit)
    quote: *trpolecun
    study: trpo_init
    a: naive
    b: xavier
    metric: final
    expect: not_less
    note: As for orthogonal; the significant Xavier gap is the per-task claims below.
  - id: trpo_init.xavier_below_lecun_on_swingup.final
    section: §4.1, App. A (Fig. TRPOInit)
    quote: &trpoxavier "The difference in performance for the Xavier scheme is statistically significant, at least in cartpole-swingup and cheetah-run."
    study: trpo_init
    a: xavier
    b: naive
    metric: final
    expect: less
    tasks: [cartpole_swingup]
    note: A claim about each of the two tasks, so one claim per task.
  - id: trpo_init.xavier_below_lecun_on_cheetah.final
    section: §4.1, App. A (Fig. TRPOInit)
    quote: *trpoxavier
    study: trpo_init
    a: xavier
    b: naive
    metric: final
    expect: less
    tasks: [cheetah_run]

  # --- §4.2 input normalisation (Figs. TRPONorm, TD3Norm) -------------------------------------
  - id: trpo_norm.normalisation_helps_complex_tasks.final
    section: §4.2 (Fig. TRPONorm)
    quote: "With input normalization, the algorithm achieves significantly better performance in those tasks, as shown in figure TRPONorm."
    study: trpo_norm
    a: obs
    b: none
    metric: final
    expect: greater
    tasks: [acrobot_swingup, cheetah_run, hopper_hop, walker_run]
    note: '"those tasks" are "the more complex tasks, where the algorithm fails to converge".'
  - id: trpo_norm.normalisation_reduces_curve_variance
    section: §4.2 (Fig. TRPONorm)
    quote: "Furthermore, the confidence bounds indicate that the variance of the learning curve is reduced when normalization is employed."
    study: trpo_norm
    a: obs
    b: none
    metric: auc_spread
    expect: less
    note: Brown-Forsythe contrast of the across-seed spread of the AUC (absolute deviation from the arm's median).
  - id: td3_norm.normalisation_hurts.final
    section: §4.2 (Fig. TD3Norm)
    quote: "This effect is not observable for TD3, where input normalization decreases the overall performance, as shown in figure TD3Norm."
    study: td3_norm
    a: obs
    b: none
    metric: final
    expect: less
  - id: sac_norm.normalisation_hurts.final
    section: §4.2 (text)
    quote: "Similar results were observed with SAC, which might indicate an incompatibility of input normalization with a replay buffer."
    study: sac_norm
    a: obs
    b: none
    metric: final
    expect: less

  # --- §4.3 adaptive learning: PPO vanilla, LRS, AN (Figs. adaptive0, adaptive1KL) ------------
  - id: ppo_adaptive.lrs_an_beats_vanilla.final
    section: §4.3 (Fig. adaptive0)
    quote: &lrsan "The combination of LRS and AN are necessary to exhibit any learning progress for some environments."
    study: ppo_adaptive
    a: lrs+an
    b: none
    metric: final
    expect: greater
  - id: ppo_adaptive.lrs_an_beats_lrs.final
    section: §4.3 (Fig. adaptive0)
    quote: *lrsan
    study: ppo_adaptive
    a: lrs+an
    b: lrs
    metric: final
    expect: greater
  - id: ppo_adaptive.lrs_an_beats_an.final
    section: §4.3 (Fig. adaptive0)
    quote: *lrsan
    study: ppo_adaptive
    a: lrs+an
    b: an
    metric: final
    expect: greater
  - id: ppo_adaptive.vanilla_violates_trust_region.kl_mean
    section: §4.3 (Fig. adaptive1KL)
    quote: "Figure adaptive1KL shows how the KL-Divergence of the vanilla implementation violates the desired trust region."
    study: ppo_adaptive
    a: none
    b: 0.01
    metric: kl_mean
    expect: greater
  - id: ppo_adaptive.vanilla_spikes_on_cartpole.kl_peak
    section: §4.3 (Fig. adaptive1KL)
    quote: "Especially in the cartpole environment, large spikes are observable."
    study: ppo_adaptive
    a: none
    b: lrs+an
    metric: kl_peak
    expect: greater
    tasks: [cartpole_balance, cartpole_swingup]
  - id: ppo_adaptive.lrs_lowers_mean_kl.kl_mean
    section: §4.3 (Fig. adaptive1KL)
    quote: &lrskl "LRS seems to reduce the average KL-Divergence but still allows for occasional spikes. Contrarily, AN does not reduce the average but filters the spikes."
    study: ppo_adaptive
    a: lrs
    b: none
    metric: kl_mean
    expect: less
  - id: ppo_adaptive.lrs_spikes_more_than_an.kl_peak
    section: §4.3 (Fig. adaptive1KL)
    quote: *lrskl
    study: ppo_adaptive
    a: lrs
    b: an
    metric: kl_peak
    expect: greater
  - id: ppo_adaptive.an_keeps_mean_kl.kl_mean
    section: §4.3 (Fig. adaptive1KL)
    quote: *lrskl
    study: ppo_adaptive
    a: an
    b: none
    metric: kl_mean
    expect: equivalent
  - id: ppo_adaptive.an_filters_spikes.kl_peak
    section: §4.3 (Fig. adaptive1KL)
    quote: *lrskl
    study: ppo_adaptive
    a: an
    b: none
    metric: kl_peak
    expect: less
  - id: ppo_adaptive.lrs_an_low_kl.kl_mean
    section: §4.3 (Fig. adaptive1KL)
    quote: "Using both techniques together achieves low KL-Divergence in all environments."
    study: ppo_adaptive
    a: lrs+an
    b: none
    metric: kl_mean
    expect: less
  - id: ppo_adaptive.lrs_an_above_threshold.kl_mean
    section: §4.3 (Fig. adaptive1KL)
    quote: "Even with both adaptation techniques, the KL-Divergence is much higher than the desired value, and performance is very good."
    study: ppo_adaptive
    a: lrs+an
    b: 0.01
    metric: kl_mean
    expect: greater
    tasks: [cartpole_balance]
    note: 'It follows "0.01 ... seems reasonable for most environments except for cartpole-balance": cartpole-balance only (over every task it would contradict "low KL-Divergence in all environments").'

  # --- §4.3 LRS+AN plus one technique (Figs. adaptive2, adaptive2KL) --------------------------
  - id: ppo_adaptive_extra.kl_cutoff_not_worse.final
    section: §4.3 (Fig. adaptive2)
    quote: &cutoff "The figure shows that KL-Cutoff generally achieves performance as good as or better than the adapted baseline. However, it does reduce the learning speed slightly."
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an
    metric: final
    expect: not_less
  - id: ppo_adaptive_extra.kl_cutoff_slower.auc
    section: §4.3 (Fig. adaptive2)
    quote: *cutoff
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an
    metric: auc
    expect: less
  - id: ppo_adaptive_extra.kl_stop_slower.auc
    section: §4.3 (Fig. adaptive2)
    quote: "KL-Stopping significantly reduces the learning speed and does not always provide better performance."
    study: ppo_adaptive_extra
    a: lrs+an+kl_stop
    b: lrs+an
    metric: auc
    expect: less
  - id: ppo_adaptive_extra.grad_clip_no_benefit.final
    section: §4.3 (Fig. adaptive2)
    quote: "Gradient Clipping does not seem to offer a significant benefit towards the adapted baseline."
    study: ppo_adaptive_extra
    a: lrs+an
    b: lrs+an+grad_clip
    metric: final
    expect: not_less
    note: '"no benefit" as non-inferiority of the adapted baseline against gradient clipping.'
  - id: ppo_adaptive_extra.kl_cutoff_beats_kl_stop.final
    section: §4.3, §5
    quote: &best "We observe the best performance when using a combination of Learning Rate Scheduling, Advantage Normalization, and KL-Cutoff."
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an+kl_stop
    metric: final
    expect: greater
  - id: ppo_adaptive_extra.kl_cutoff_beats_grad_clip.final
    section: §4.3, §5
    quote: *best
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an+grad_clip
    metric: final
    expect: greater
  - id: ppo_adaptive_extra.kl_cutoff_holds_threshold.kl_mean
    section: §4.3 (Fig. adaptive2KL)
    quote: &holds "The only technique, which manages to uphold the desired threshold is KL-Cutoff."
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: 0.01
    metric: kl_mean
    expect: less
  - id: ppo_adaptive_extra.kl_stop_misses_threshold.kl_mean
    section: §4.3 (Fig. adaptive2KL)
    quote: *holds
    study: ppo_adaptive_extra
    a: lrs+an+kl_stop
    b: 0.01
    metric: kl_mean
    expect: greater
  - id: ppo_adaptive_extra.grad_clip_misses_threshold.kl_mean
    section: §4.3 (Fig. adaptive2KL)
    quote: *holds
    study: ppo_adaptive_extra
    a: lrs+an+grad_clip
    b: 0.01
    metric: kl_mean
    expect: greater
  - id: ppo_adaptive_extra.kl_cutoff_fewer_violations_than_kl_stop.kl_above
    section: §4.3 (Fig. adaptive2KL)
    quote: *holds
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an+kl_stop
    metric: kl_above
    expect: less
  - id: ppo_adaptive_extra.kl_cutoff_fewer_violations_than_grad_clip.kl_above
    section: §4.3 (Fig. adaptive2KL)
    quote: *holds
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an+grad_clip
    metric: kl_above
    expect: less
  - id: ppo_adaptive_extra.kl_stop_raises_mean_kl.kl_mean
    section: §4.3 (Fig. adaptive2KL)
    quote: "KL-Stopping even increases the average KL-Divergence by not allowing the clipped objective to optimize over enough epochs."
    study: ppo_adaptive_extra
    a: lrs+an+kl_stop
    b: lrs+an
    metric: kl_mean
    expect: greater

  # --- §5 conclusions (composites of the contrasts above, plus what they need) ----------------
  - id: sac_init.orthogonal_not_worse_than_lecun.final
    section: §5
    quote: &orthbest "Currently, Orthogonal initialization provides the best results and can be used for any architecture."
    study: sac_init
    a: orthogonal
    b: naive
    metric: final
    expect: not_less
  - id: trpo_init.orthogonal_not_worse_than_lecun.final
    section: §5
    quote: *orthbest
    study: trpo_init
    a: orthogonal
    b: naive
    metric: final
    expect: not_less
  - id: trpo_init.orthogonal_not_worse_than_xavier.final
    section: §5
    quote: *orthbest
    study: trpo_init
    a: orthogonal
    b: xavier
    metric: final
    expect: not_less
  - id: conclusion.orthogonal_best_overall
    section: §5
    quote: *orthbest
    all_of: [td3_init.orthogonal_beats_lecun.final, td3_init.orthogonal_beats_kaiming.final,
             sac_init.kaiming_below_orthogonal.final, sac_init.orthogonal_not_worse_than_lecun.final,
             trpo_init.orthogonal_not_worse_than_lecun.final, trpo_init.orthogonal_not_worse_than_xavier.final]
  - id: trpo_norm.normalisation_helps.final
    section: §5
    quote: &normconc "Input normalization improved the performance of TRPO, but could not do so for TD3 and SAC."
    study: trpo_norm
    a: obs
    b: none
    metric: final
    expect: greater
  - id: td3_norm.normalisation_no_gain.final
    section: §5
    quote: *normconc
    study: td3_norm
    a: none
    b: obs
    metric: final
    expect: not_less
    note: '"could not do so": no gain (non-inferiority of the plain inputs), weaker than §4.2''s "decreases".'
  - id: sac_norm.normalisation_no_gain.final
    section: §5
    quote: *normconc
    study: sac_norm
    a: none
    b: obs
    metric: final
    expect: not_less
  - id: conclusion.normalisation_helps_trpo_not_q_learning
    section: §5
    quote: *normconc
    all_of: [trpo_norm.normalisation_helps.final, td3_norm.normalisation_no_gain.final, sac_norm.normalisation_no_gain.final]
  - id: conclusion.ppo_needs_adaptive_techniques
    section: §4.3, §5
    quote: "In general, it can be seen that without these techniques, PPO is unable to solve the benchmark tasks. [...] Our experiments show that the algorithm could not achieve state-of-the-art performance without such methods."
    all_of: [ppo_adaptive.lrs_an_beats_vanilla.final]
  - id: conclusion.best_ppo_combination
    section: §5
    quote: *best
    all_of: [ppo_adaptive_extra.kl_cutoff_not_worse.final, ppo_adaptive_extra.kl_cutoff_beats_kl_stop.final,
             ppo_adaptive_extra.kl_cutoff_beats_grad_clip.final]

  # --- beyond the paper: bfloat16 changes nothing that matters (docs/performance.md, "bfloat16") --
  # The margin is the table's default (min_effect above): 50 return points, 5% of dm_control's
  # [0, 1000], the smallest difference the paper's own contrasts treat as an effect.
  - id: precision.td3_bfloat16_equivalent.final
    section: beyond the paper (docs/performance.md)
    quote: &bf16 "bfloat16 off-policy training proven harmless by our own statistics (the cost issue: a default changes only if equivalence holds)"
    study: precision_td3_sac
    a: {algo: td3, algo.precision: bfloat16}
    b: {algo: td3, algo.precision: float32}
    metric: final
    expect: equivalent
    figure: precision_td3_curves
  - id: precision.td3_bfloat16_equivalent.auc
    section: beyond the paper (docs/performance.md)
    quote: *bf16
    study: precision_td3_sac
    a: {algo: td3, algo.precision: bfloat16}
    b: {algo: td3, algo.precision: float32}
    metric: auc
    expect: equivalent
    figure: precision_td3_curves
  - id: precision.sac_bfloat16_equivalent.final
    section: beyond the paper (docs/performance.md)
    quote: *bf16
    study: precision_td3_sac
    a: {algo: sac, algo.precision: bfloat16}
    b: {algo: sac, algo.precision: float32}
    metric: final
    expect: equivalent
    figure: precision_sac_curves
  - id: precision.sac_bfloat16_equivalent.auc
    section: beyond the paper (docs/performance.md)
    quote: *bf16
    study: precision_td3_sac
    a: {algo: sac, algo.precision: bfloat16}
    b: {algo: sac, algo.precision: float32}
    metric: auc
    expect: equivalent
    figure: precision_sac_curves
  - id: precision.bfloat16_harmless
    section: beyond the paper (docs/performance.md)
    quote: *bf16
    all_of: [precision.td3_bfloat16_equivalent.final, precision.td3_bfloat16_equivalent.auc,
             precision.sac_bfloat16_equivalent.final, precision.sac_bfloat16_equivalent.auc]
