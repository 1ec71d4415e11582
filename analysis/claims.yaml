# Every claim of the paper's §4 (Experimental Analysis), §5 (Discussion and Conclusion) and
# appendix as a testable contrast, evaluated by `python -m ablate_rl.analysis report` into
# claims.md / claims.csv. Format and verdict rules: docs/analysis.md ("Claims and verdicts").
# Sections are numbered as the sweeps are (§4 = Experimental Analysis, §5 = Discussion).
# Arms are the labels of sweeps/*.yaml (`naive`, `obs`, `lrs+an`) or {factor: value} mappings;
# the paper's "LeCun" is the authors' `naive` scheme (docs/techniques.md), so claims about LeCun
# keep the paper's name in their ids and quotes and contrast the `naive` arm;
# `b` may be a number (a one-sample contrast). Tasks: `all` (every task both arms have) or a list.
#
# Scope (docs/analysis.md, "Scope"): `each` = every listed task holds on its own; `some` = at
# least one does; `mean` = the average over tasks, only where the paper speaks of the whole
# ("overall", "generally", "in general"). `scope_words` are the words of the quote that decide
# it; a sentence with no task quantifier and no qualifier speaks of every task it shows (each).
#
# Pre-registration: these claims were first registered before any run; every claim changed after
# the first verdicts says so in `revised_after_results` (shown in claims.md).
defaults:
  alpha: 0.05
  power: 0.8
  kl_threshold: 0.01          # the paper's desired KL (PPO's max KL 0.01)
  score_range: [0, 1000]      # dm_control returns
  return_fraction: 0.05       # final, auc: 5% of the score range = 50 (auc_spread: half, 25)
  kl_fraction:                # of kl_threshold
    kl_mean: 0.25             # 0.0025: a quarter of the target
    kl_peak: 1.0              # 0.01: a spike one trust region higher
  min_effect:                 # metrics whose unit is neither returns nor KL
    kl_above: 0.1             # share of updates above the threshold
    action_sd: 0.04           # one histogram bin (50 bins over [-1, 1])
    mean_action_sd: 0.04
    edge_mass: 0.05           # half the mass a uniform distribution puts in the edge band |a| > 0.9 (initdist.EDGE_BAND)
    mass_at_limits: 0.05


# Revisions after the first verdicts (2026-12-19, an audit of the registry against the paper's wording).
x-revisions:
  - &rev_each "2026-12-19: scope each, stated from the quote (was the mean over tasks, where opposite per-task effects cancel); minimum effect 5% of the score range; final = mean of the last 3 evaluations (was the last 10%); a directional claim needs the minimum effect. Why: audit of the registry against the paper's wording of the first verdicts."
  - &rev_some "2026-12-19: scope some, stated from the quote (was the mean over tasks); minimum effect 5% of the score range; final = mean of the last 3 evaluations (was the last 10%); a directional claim needs the minimum effect. Why: audit of the registry against the paper's wording of the first verdicts."
  - &rev_mean "2026-12-19: scope mean now stated from the quote (the paper speaks of the whole); minimum effect 5% of the score range; final = mean of the last 3 evaluations (was the last 10%). Why: audit of the registry against the paper's wording of the first verdicts."
  - &rev_equiv "2026-12-19: scope each (was the mean over tasks); margin 5% of the score range; tasks where no arm leaves its initial return are not informative (were counted as equivalent); final = mean of the last 3 evaluations. Why: audit of the registry against the paper's wording of the first verdicts."
  - &rev_kl "2026-12-19: scope stated from the quote (was the mean over tasks); KL minimum effects from the 0.01 target (kl_mean 0.0025, was 0.005 = LRS's observed effect; kl_peak 0.01, was 0.05, above every observed peak); runs that diverge before their first update count by the survivorship rule; against 0.01, the runs' geometric mean on the log scale (the mean's t test over-rejects on skewed KL); the exact KL (chosen after results: approx_kl runs low). Why: an audit of the registry against the paper's wording."
  - &rev_init "2026-12-19: a bootstrap over the sampled policies with a minimum effect (was a comparison of two averages without a test); edges = |a| > 0.9 (was |a| >= 1 - 1e-6, which a tanh-squashed action never reaches). Why: an audit of the registry against the paper's wording."
  - &rev_new "2026-12-19: registered after the first verdicts (an audit found the paper's sentence registered nowhere)."
  - &rev_origin "2026-12-19: moved to the project's own claims (counted apart from the paper's); scope each; margin 5% of the score range; final = last 3 evaluations. Why: an audit of the registry against the paper's wording."

claims:
  # --- §4.1 the initial action distribution (Fig. histInit; initdist CSVs, no training) ------
  # Each row of data/initdist_<algo>_policies.csv is one freshly initialised policy (100 per
  # scheme, 5000 standard-normal states, cartpole-swingup's shapes): a bootstrap over policies.
  - id: initdist.td3.kaiming_spreads_more_than_orthogonal
    section: §4.1 (Fig. histInit)
    quote: &spread "It shows that the mean spread increases with the different initializations, starting with the LeCun and reaching its maximum with Xavier/Kaiming initialization."
    algo: td3
    metric: action_sd
    a: kaiming
    b: orthogonal
    expect: greater
    revised_after_results: *rev_init
  - id: initdist.td3.orthogonal_spreads_more_than_lecun
    section: §4.1 (Fig. histInit)
    quote: *spread
    algo: td3
    metric: action_sd
    a: orthogonal
    b: naive
    expect: greater
    revised_after_results: *rev_init
  - id: initdist.sac.kaiming_spreads_more_than_orthogonal
    section: §4.1 (Fig. histInit)
    quote: *spread
    algo: sac
    metric: action_sd
    a: kaiming
    b: orthogonal
    expect: greater
    revised_after_results: *rev_init
  - id: initdist.sac.orthogonal_spreads_more_than_lecun
    section: §4.1 (Fig. histInit)
    quote: *spread
    algo: sac
    metric: action_sd
    a: orthogonal
    b: naive
    expect: greater
    revised_after_results: *rev_init
    note: The SAC paragraph calls the LeCun and Orthogonal distributions similar (initdist.sac.lecun_like_orthogonal); the two sentences cannot both hold beyond the minimum effect.
  - id: initdist.sac.lecun_like_orthogonal.action_sd
    section: §4.1
    quote: &saclikedist "The similar action distributions under LeCun and Orthogonal initialization result in almost identical learning behavior for all environments."
    algo: sac
    metric: action_sd
    a: naive
    b: orthogonal
    expect: equivalent
    revised_after_results: *rev_new
  - id: initdist.sac.lecun_like_orthogonal.edge_mass
    section: §4.1
    quote: *saclikedist
    algo: sac
    metric: edge_mass
    a: naive
    b: orthogonal
    expect: equivalent
    revised_after_results: *rev_new
  - id: initdist.sac.lecun_like_orthogonal
    section: §4.1
    quote: *saclikedist
    all_of: [initdist.sac.lecun_like_orthogonal.action_sd, initdist.sac.lecun_like_orthogonal.edge_mass]
    revised_after_results: *rev_new
  - id: initdist.trpo.xavier_spreads_more_than_orthogonal
    section: §4.1 (Fig. histInit)
    quote: *spread
    algo: trpo
    metric: action_sd
    a: xavier
    b: orthogonal
    expect: greater
    revised_after_results: *rev_init
  - id: initdist.trpo.lecun_spreads_least
    section: §4.1
    quote: &trpomeans "The initialization scheme that provides the least amount of spread to the means is LeCun."
    algo: trpo
    metric: mean_action_sd
    a: naive
    b: orthogonal
    expect: less
    revised_after_results: *rev_init
  - id: initdist.trpo.lecun_spreads_means_less_than_xavier
    section: §4.1, App. A
    quote: *trpomeans
    algo: trpo
    metric: mean_action_sd
    a: naive
    b: xavier
    expect: less
    revised_after_results: *rev_init
  - id: initdist.trpo.lecun_less_mass_at_edges_than_orthogonal
    section: §4.1, App. A
    quote: &trpomass "Due to the high standard deviation at the start of training and the unbounded policy, most of the probability density is focused on the edges. The smaller the estimated means' variation, the smaller the overall variance of the initial action distribution will be. This, in turn, leads to more probability density for the actions in the center of the distribution."
    algo: trpo
    metric: edge_mass
    a: naive
    b: orthogonal
    expect: less
    revised_after_results: *rev_init
  - id: initdist.trpo.lecun_less_mass_at_edges_than_xavier
    section: §4.1, App. A
    quote: *trpomass
    algo: trpo
    metric: edge_mass
    a: naive
    b: xavier
    expect: less
    revised_after_results: *rev_init
  - id: initdist.trpo.most_density_at_edges.naive
    section: §4.1, App. A
    quote: &trpomost "Due to the high standard deviation at the start of training and the unbounded policy, most of the probability density is focused on the edges."
    algo: trpo
    metric: edge_mass
    a: naive
    b: 0.5
    expect: greater
    note: '"most of the probability density" = more than half of the actions in the edge band |a| > 0.9 (clipped actions included), for each scheme the paper shows.'
    revised_after_results: *rev_new
  - id: initdist.trpo.most_density_at_edges.xavier
    section: §4.1, App. A
    quote: *trpomost
    algo: trpo
    metric: edge_mass
    a: xavier
    b: 0.5
    expect: greater
    revised_after_results: *rev_new
  - id: initdist.trpo.most_density_at_edges.orthogonal
    section: §4.1, App. A
    quote: *trpomost
    algo: trpo
    metric: edge_mass
    a: orthogonal
    b: 0.5
    expect: greater
    revised_after_results: *rev_new
  - id: initdist.trpo.most_density_at_edges
    section: §4.1, App. A
    quote: *trpomost
    all_of: [initdist.trpo.most_density_at_edges.naive, initdist.trpo.most_density_at_edges.xavier,
             initdist.trpo.most_density_at_edges.orthogonal]
    revised_after_results: *rev_new
  - id: initdist.td3.kaiming_edges_hold_much_mass_by_clipping
    section: §4.1
    quote: "With TD3's low noise level for exploration, the different initialization schemes greatly impact the initial action distribution. If the spread of the action distribution is larger than the action limits of the environment, the edges account for a lot of the probability mass due to action clipping."
    algo: td3
    metric: mass_at_limits
    a: kaiming
    b: 0.1
    expect: greater
    note: 'Kaiming has the widest spread (the sentence above). "A lot of the probability mass" at the clipped limits ±1 = more than a uniform distribution puts in the whole edge band |a| > 0.9 (0.1), with the minimum effect on top.'
    revised_after_results: *rev_new
  - id: initdist.sac.kaiming_more_mass_at_edges_than_lecun
    section: §4.1
    quote: &sacmass "The initial action distribution of SAC's stochastic policy is close to uniform. Only the Kaiming initialized version has more probability mass at the edges."
    algo: sac
    metric: edge_mass
    a: kaiming
    b: naive
    expect: greater
    revised_after_results: *rev_init
  - id: initdist.sac.kaiming_more_mass_at_edges_than_orthogonal
    section: §4.1
    quote: *sacmass
    algo: sac
    metric: edge_mass
    a: kaiming
    b: orthogonal
    expect: greater
    revised_after_results: *rev_init

  # --- §4.1 TD3 initialisation (Fig. TD3Init) -------------------------------------------------
  - id: td3_init.orthogonal_beats_lecun.final
    section: §4.1 (Fig. TD3Init)
    quote: &td3orth "Orthogonal initialization outperforms all other schemes in terms of learning speed and final performance."
    scope: each
    scope_words: &td3orthw "Orthogonal initialization outperforms all other schemes"
    study: td3_init
    a: orthogonal
    b: naive
    metric: final
    expect: greater
    revised_after_results: *rev_each
  - id: td3_init.orthogonal_beats_kaiming.final
    section: §4.1 (Fig. TD3Init)
    quote: "Orthogonal initialization outperforms all other schemes in terms of learning speed and final performance. In more complex environments, Kaiming initialization only slows down the convergence, but the final performance is almost as good as with Orthogonal initialization. In the cartpole environment, the final performance is significantly worse."
    scope: some
    scope_words: "In the cartpole environment, the final performance is significantly worse"
    study: td3_init
    a: orthogonal
    b: kaiming
    metric: final
    expect: greater
    note: The next sentences limit the final-performance gap against Kaiming to cartpole, so "outperforms" in final performance holds on at least one task.
    revised_after_results: *rev_some
  - id: td3_init.orthogonal_beats_lecun.auc
    section: §4.1 (Fig. TD3Init)
    quote: *td3orth
    scope: each
    scope_words: *td3orthw
    study: td3_init
    a: orthogonal
    b: naive
    metric: auc
    expect: greater
    revised_after_results: *rev_each
  - id: td3_init.orthogonal_beats_kaiming.auc
    section: §4.1 (Fig. TD3Init)
    quote: *td3orth
    scope: each
    scope_words: *td3orthw
    study: td3_init
    a: orthogonal
    b: kaiming
    metric: auc
    expect: greater
    revised_after_results: *rev_each
  - id: td3_init.kaiming_as_good_in_complex_tasks.final
    section: §4.1 (Fig. TD3Init)
    quote: &kaiming "In more complex environments, Kaiming initialization only slows down the convergence, but the final performance is almost as good as with Orthogonal initialization."
    scope: each
    scope_words: &kaimingw "In more complex environments"
    study: td3_init
    a: kaiming
    b: orthogonal
    metric: final
    expect: equivalent
    tasks: [acrobot_swingup, cheetah_run, hopper_hop, walker_run]
    revised_after_results: *rev_equiv
  - id: td3_init.kaiming_slower_in_complex_tasks.auc
    section: §4.1 (Fig. TD3Init)
    quote: *kaiming
    scope: each
    scope_words: *kaimingw
    study: td3_init
    a: kaiming
    b: orthogonal
    metric: auc
    expect: less
    tasks: [acrobot_swingup, cheetah_run, hopper_hop, walker_run]
    revised_after_results: *rev_each
  - id: td3_init.kaiming_worse_on_cartpole.final
    section: §4.1 (Fig. TD3Init)
    quote: "In the cartpole environment, the final performance is significantly worse. This drop in performance is due to some of the runs using the Kaiming method, not resulting in any learning."
    scope: each
    scope_words: "In the cartpole environment"
    study: td3_init
    a: kaiming
    b: orthogonal
    metric: final
    expect: less
    tasks: [cartpole_balance, cartpole_swingup]
    note: '"the cartpole environment" is both of its tasks.'
    revised_after_results: *rev_each
  - id: td3_init.kaiming_unreliable_on_cartpole.auc_spread
    section: §4.1 (Fig. TD3Init)
    quote: "In the cartpole environment, the final performance is significantly worse. This drop in performance is due to some of the runs using the Kaiming method, not resulting in any learning."
    scope: each
    scope_words: "In the cartpole environment"
    study: td3_init
    a: kaiming
    b: orthogonal
    metric: auc_spread
    expect: greater
    tasks: [cartpole_balance, cartpole_swingup]
    note: Some runs learning and some not shows as a wider across-seed spread of the AUC (Brown-Forsythe).
    revised_after_results: *rev_each

  # --- §4.1 TD3 warm start (Fig. TD3LateStart) ------------------------------------------------
  - id: td3_warmstart.warmstart_improves_lecun.final
    section: §4.1 (Fig. TD3LateStart)
    quote: &warm "This increases the performance and learning speed in our experiments but does not achieve similar performance levels as TD3 with orthogonal initialization."
    scope: each
    scope_words: &warmw "This increases the performance and learning speed in our experiments"
    study: td3_warmstart
    a: {init: naive, algo.warmup_steps: 10000}
    b: {init: naive, algo.warmup_steps: 0}
    metric: final
    expect: greater
    revised_after_results: *rev_each
  - id: td3_warmstart.warmstart_improves_lecun.auc
    section: §4.1 (Fig. TD3LateStart)
    quote: *warm
    scope: each
    scope_words: *warmw
    study: td3_warmstart
    a: {init: naive, algo.warmup_steps: 10000}
    b: {init: naive, algo.warmup_steps: 0}
    metric: auc
    expect: greater
    revised_after_results: *rev_each
  - id: td3_warmstart.warmstart_below_orthogonal.final
    section: §4.1 (Fig. TD3LateStart)
    quote: "The proposed technique claims to remove the dependency on the initial policy parameters. If this was the case, it should perform at least as good as the best initialization scheme. [...] does not achieve similar performance levels as TD3 with orthogonal initialization."
    scope: some
    scope_words: "does not achieve similar performance levels"
    study: td3_warmstart
    a: {init: naive, algo.warmup_steps: 10000}
    b: {init: orthogonal, algo.warmup_steps: 0}
    metric: final
    expect: less
    note: 'The negation of "at least as good" on the benchmark: worse on at least one task.'
    revised_after_results: *rev_some

  # --- §4.1 SAC initialisation (Fig. SACInit) -------------------------------------------------
  - id: sac_init.kaiming_below_orthogonal.final
    section: §4.1 (Fig. SACInit)
    quote: &sackaiming "This concentration of probability mass results in a downgrade of learning speed and the final performance shown in figure SACInit."
    scope: each
    scope_words: &sackaimingw "results in a downgrade of learning speed and the final performance"
    study: sac_init
    a: kaiming
    b: orthogonal
    metric: final
    expect: less
    revised_after_results: *rev_each
  - id: sac_init.kaiming_below_lecun.final
    section: §4.1 (Fig. SACInit)
    quote: *sackaiming
    scope: each
    scope_words: *sackaimingw
    study: sac_init
    a: kaiming
    b: naive
    metric: final
    expect: less
    revised_after_results: *rev_each
  - id: sac_init.kaiming_below_orthogonal.auc
    section: §4.1 (Fig. SACInit)
    quote: *sackaiming
    scope: each
    scope_words: *sackaimingw
    study: sac_init
    a: kaiming
    b: orthogonal
    metric: auc
    expect: less
    revised_after_results: *rev_each
  - id: sac_init.kaiming_below_lecun.auc
    section: §4.1 (Fig. SACInit)
    quote: *sackaiming
    scope: each
    scope_words: *sackaimingw
    study: sac_init
    a: kaiming
    b: naive
    metric: auc
    expect: less
    revised_after_results: *rev_each
  - id: sac_init.lecun_like_orthogonal.final
    section: §4.1 (Fig. SACInit)
    quote: &saclike "The similar action distributions under LeCun and Orthogonal initialization result in almost identical learning behavior for all environments."
    scope: each
    scope_words: &saclikew "almost identical learning behavior for all environments"
    study: sac_init
    a: naive
    b: orthogonal
    metric: final
    expect: equivalent
    revised_after_results: *rev_equiv
  - id: sac_init.lecun_like_orthogonal.auc
    section: §4.1 (Fig. SACInit)
    quote: *saclike
    scope: each
    scope_words: *saclikew
    study: sac_init
    a: naive
    b: orthogonal
    metric: auc
    expect: equivalent
    revised_after_results: *rev_equiv

  # --- §4.1 / App. A TRPO initialisation (Fig. TRPOInit) --------------------------------------
  - id: trpo_init.lecun_slightly_above_orthogonal.final
    section: §4.1, App. A (Fig. TRPOInit)
    quote: &trpolecun "The performance of this initialization scheme is slightly better than that of Xavier and Orthogonal initialization. However, we do not observe a statistically significant effect, and experiments with more samples need to be conducted for confirmation."
    scope: each
    scope_words: &trpolecunw "The performance of this initialization scheme is slightly better"
    study: trpo_init
    a: naive
    b: orthogonal
    metric: final
    expect: not_less
    note: '"slightly better [...] not statistically significant": LeCun at least as good (non-inferiority), not a significant gain.'
    revised_after_results: *rev_equiv
  - id: trpo_init.lecun_slightly_above_xavier.final
    section: §4.1, App. A (Fig. TRPOInit)
    quote: *trpolecun
    scope: each
    scope_words: *trpolecunw
    study: trpo_init
    a: naive
    b: xavier
    metric: final
    expect: not_less
    note: As for orthogonal; the significant Xavier gap is the per-task claim below.
    revised_after_results: *rev_equiv
  - id: trpo_init.xavier_below_lecun_on_swingup_and_cheetah.final
    section: §4.1, App. A (Fig. TRPOInit)
    quote: "The difference in performance for the Xavier scheme is statistically significant, at least in cartpole-swingup and cheetah-run."
    scope: each
    scope_words: "at least in cartpole-swingup and cheetah-run"
    study: trpo_init
    a: xavier
    b: naive
    metric: final
    expect: less
    tasks: [cartpole_swingup, cheetah_run]
    revised_after_results: "2026-12-19: one claim with scope each over the two named tasks (were two one-task claims); minimum effect 5% of the score range; final = last 3 evaluations. Why: an audit of the registry against the paper's wording."

  # --- §4.2 input normalisation (Figs. TRPONorm, TD3Norm) -------------------------------------
  - id: trpo_norm.normalisation_helps_complex_tasks.final
    section: §4.2 (Fig. TRPONorm)
    quote: "The slower convergence is especially evident in the performance of the more complex tasks, where the algorithm fails to converge in the given 1000 episodes. With input normalization, the algorithm achieves significantly better performance in those tasks, as shown in figure TRPONorm."
    scope: each
    scope_words: "significantly better performance in those tasks"
    study: trpo_norm
    a: obs
    b: none
    metric: final
    expect: greater
    tasks: [acrobot_swingup, cheetah_run, hopper_hop, walker_run]
    note: '"those tasks" are "the more complex tasks, where the algorithm fails to converge".'
    revised_after_results: *rev_each
  - id: trpo_norm.normalisation_reduces_curve_variance
    section: §4.2 (Fig. TRPONorm)
    quote: "Furthermore, the confidence bounds indicate that the variance of the learning curve is reduced when normalization is employed."
    scope: each
    scope_words: "the variance of the learning curve is reduced"
    study: trpo_norm
    a: obs
    b: none
    metric: auc_spread
    expect: less
    note: Brown-Forsythe contrast of the across-seed spread of the AUC (absolute deviation from the arm's median).
    revised_after_results: *rev_each
  - id: td3_norm.normalisation_hurts.final
    section: §4.2 (Fig. TD3Norm)
    quote: "This effect is not observable for TD3, where input normalization decreases the overall performance, as shown in figure TD3Norm."
    scope: mean
    scope_words: "decreases the overall performance"
    study: td3_norm
    a: obs
    b: none
    metric: final
    expect: less
    revised_after_results: *rev_mean
  - id: sac_norm.normalisation_hurts.final
    section: §4.2 (text)
    quote: "This effect is not observable for TD3, where input normalization decreases the overall performance, as shown in figure TD3Norm. Similar results were observed with SAC, which might indicate an incompatibility of input normalization with a replay buffer."
    scope: mean
    scope_words: "decreases the overall performance"
    study: sac_norm
    a: obs
    b: none
    metric: final
    expect: less
    revised_after_results: *rev_mean

  # --- §4.3 adaptive learning: PPO vanilla, LRS, AN (Figs. adaptive0, adaptive1KL) ------------
  - id: ppo_adaptive.lrs_an_beats_vanilla.final
    section: §4.3 (Fig. adaptive0)
    quote: &lrsan "The combination of LRS and AN are necessary to exhibit any learning progress for some environments."
    scope: some
    scope_words: &lrsanw "for some environments"
    study: ppo_adaptive
    a: lrs+an
    b: none
    metric: final
    expect: greater
    revised_after_results: *rev_some
  - id: ppo_adaptive.lrs_an_beats_lrs.final
    section: §4.3 (Fig. adaptive0)
    quote: *lrsan
    scope: some
    scope_words: *lrsanw
    study: ppo_adaptive
    a: lrs+an
    b: lrs
    metric: final
    expect: greater
    revised_after_results: *rev_some
  - id: ppo_adaptive.lrs_an_beats_an.final
    section: §4.3 (Fig. adaptive0)
    quote: *lrsan
    scope: some
    scope_words: *lrsanw
    study: ppo_adaptive
    a: lrs+an
    b: an
    metric: final
    expect: greater
    revised_after_results: *rev_some
  - id: ppo_adaptive.vanilla_violates_trust_region.kl_mean
    section: §4.3 (Fig. adaptive1KL)
    quote: "Figure adaptive1KL shows how the KL-Divergence of the vanilla implementation violates the desired trust region."
    scope: each
    scope_words: "the KL-Divergence of the vanilla implementation violates the desired trust region"
    study: ppo_adaptive
    a: none
    b: 0.01
    metric: kl_mean
    expect: greater
    revised_after_results: *rev_kl
  - id: ppo_adaptive.vanilla_spikes_on_cartpole.kl_peak
    section: §4.3 (Fig. adaptive1KL)
    quote: "Especially in the cartpole environment, large spikes are observable."
    scope: each
    scope_words: "in the cartpole environment"
    study: ppo_adaptive
    a: none
    b: lrs+an
    metric: kl_peak
    expect: greater
    tasks: [cartpole_balance, cartpole_swingup]
    revised_after_results: *rev_kl
  - id: ppo_adaptive.lrs_lowers_mean_kl.kl_mean
    section: §4.3 (Fig. adaptive1KL)
    quote: &lrskl "LRS seems to reduce the average KL-Divergence but still allows for occasional spikes. Contrarily, AN does not reduce the average but filters the spikes."
    scope: each
    scope_words: &lrsklw "LRS seems to reduce the average KL-Divergence"
    study: ppo_adaptive
    a: lrs
    b: none
    metric: kl_mean
    expect: less
    note: The average is over updates (the KL plot); no task qualifier, so every task.
    revised_after_results: *rev_kl
  - id: ppo_adaptive.lrs_spikes_more_than_an.kl_peak
    section: §4.3 (Fig. adaptive1KL)
    quote: *lrskl
    scope: each
    scope_words: "still allows for occasional spikes"
    study: ppo_adaptive
    a: lrs
    b: an
    metric: kl_peak
    expect: greater
    revised_after_results: *rev_kl
  - id: ppo_adaptive.an_keeps_mean_kl.kl_mean
    section: §4.3 (Fig. adaptive1KL)
    quote: *lrskl
    scope: each
    scope_words: "AN does not reduce the average"
    study: ppo_adaptive
    a: an
    b: none
    metric: kl_mean
    expect: equivalent
    revised_after_results: *rev_kl
  - id: ppo_adaptive.an_filters_spikes.kl_peak
    section: §4.3 (Fig. adaptive1KL)
    quote: *lrskl
    scope: each
    scope_words: "filters the spikes"
    study: ppo_adaptive
    a: an
    b: none
    metric: kl_peak
    expect: less
    revised_after_results: *rev_kl
  - id: ppo_adaptive.lrs_an_low_kl.kl_mean
    section: §4.3 (Fig. adaptive1KL)
    quote: "Using both techniques together achieves low KL-Divergence in all environments."
    scope: each
    scope_words: "in all environments"
    study: ppo_adaptive
    a: lrs+an
    b: none
    metric: kl_mean
    expect: less
    revised_after_results: *rev_kl
  - id: ppo_adaptive.lrs_an_above_threshold.kl_mean
    section: §4.3 (Fig. adaptive1KL)
    quote: "The desired average KL-Divergence is commonly set to 0.01, which seems reasonable for most environments except for cartpole-balance. [...] Even with both adaptation techniques, the KL-Divergence is much higher than the desired value, and performance is very good."
    scope: each
    scope_words: "except for cartpole-balance"
    study: ppo_adaptive
    a: lrs+an
    b: 0.01
    metric: kl_mean
    expect: greater
    tasks: [cartpole_balance]
    note: 'cartpole-balance only: over every task it would contradict "low KL-Divergence in all environments".'
    revised_after_results: *rev_kl

  # --- §4.3 LRS+AN plus one technique (Figs. adaptive2, adaptive2KL) --------------------------
  - id: ppo_adaptive_extra.kl_cutoff_not_worse.final
    section: §4.3 (Fig. adaptive2)
    quote: &cutoff "The figure shows that KL-Cutoff generally achieves performance as good as or better than the adapted baseline. However, it does reduce the learning speed slightly."
    scope: mean
    scope_words: "generally achieves performance as good as or better"
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an
    metric: final
    expect: not_less
    note: '"generally" admits exceptions on single tasks: the average over tasks (floor tasks left out).'
    revised_after_results: *rev_mean
  - id: ppo_adaptive_extra.kl_cutoff_slower.auc
    section: §4.3 (Fig. adaptive2)
    quote: *cutoff
    scope: each
    scope_words: "it does reduce the learning speed slightly"
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an
    metric: auc
    expect: less
    revised_after_results: *rev_each
  - id: ppo_adaptive_extra.kl_stop_slower.auc
    section: §4.3 (Fig. adaptive2)
    quote: "KL-Stopping significantly reduces the learning speed and does not always provide better performance."
    scope: each
    scope_words: "KL-Stopping significantly reduces the learning speed"
    study: ppo_adaptive_extra
    a: lrs+an+kl_stop
    b: lrs+an
    metric: auc
    expect: less
    revised_after_results: *rev_each
  - id: ppo_adaptive_extra.grad_clip_no_benefit.final
    section: §4.3 (Fig. adaptive2)
    quote: "Gradient Clipping does not seem to offer a significant benefit towards the adapted baseline."
    scope: each
    scope_words: "does not seem to offer a significant benefit"
    study: ppo_adaptive_extra
    a: lrs+an
    b: lrs+an+grad_clip
    metric: final
    expect: not_less
    note: '"no benefit" as non-inferiority of the adapted baseline against gradient clipping, on every task.'
    revised_after_results: *rev_equiv
  - id: ppo_adaptive_extra.kl_cutoff_beats_kl_stop.final
    section: §4.3, §5
    quote: &best "We observe the best performance when using a combination of Learning Rate Scheduling, Advantage Normalization, and KL-Cutoff."
    scope: each
    scope_words: &bestw "We observe the best performance"
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an+kl_stop
    metric: final
    expect: greater
    revised_after_results: *rev_each
  - id: ppo_adaptive_extra.kl_cutoff_beats_grad_clip.final
    section: §4.3, §5
    quote: *best
    scope: each
    scope_words: *bestw
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an+grad_clip
    metric: final
    expect: greater
    revised_after_results: *rev_each
  - id: ppo_adaptive_extra.kl_cutoff_holds_threshold.kl_mean
    section: §4.3 (Fig. adaptive2KL)
    quote: &holds "The only technique, which manages to uphold the desired threshold is KL-Cutoff."
    scope: each
    scope_words: "manages to uphold the desired threshold"
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: 0.01
    metric: kl_mean
    expect: less
    revised_after_results: *rev_kl
  - id: ppo_adaptive_extra.kl_stop_misses_threshold.kl_mean
    section: §4.3 (Fig. adaptive2KL)
    quote: *holds
    scope: some
    scope_words: &onlyw "The only technique"
    study: ppo_adaptive_extra
    a: lrs+an+kl_stop
    b: 0.01
    metric: kl_mean
    expect: greater
    note: '"The only technique": the others fail to uphold it, on at least one task.'
    revised_after_results: *rev_kl
  - id: ppo_adaptive_extra.grad_clip_misses_threshold.kl_mean
    section: §4.3 (Fig. adaptive2KL)
    quote: *holds
    scope: some
    scope_words: *onlyw
    study: ppo_adaptive_extra
    a: lrs+an+grad_clip
    b: 0.01
    metric: kl_mean
    expect: greater
    revised_after_results: *rev_kl
  - id: ppo_adaptive_extra.lrs_an_misses_threshold.kl_mean
    section: §4.3 (Fig. adaptive2KL)
    quote: *holds
    scope: some
    scope_words: *onlyw
    study: ppo_adaptive_extra
    a: lrs+an
    b: 0.01
    metric: kl_mean
    expect: greater
    note: 'The adapted baseline itself must miss it too, or "only" does not single out KL-Cutoff.'
    revised_after_results: *rev_new
  - id: ppo_adaptive_extra.only_kl_cutoff_holds_threshold
    section: §4.3 (Fig. adaptive2KL)
    quote: *holds
    all_of: [ppo_adaptive_extra.kl_cutoff_holds_threshold.kl_mean, ppo_adaptive_extra.kl_stop_misses_threshold.kl_mean,
             ppo_adaptive_extra.grad_clip_misses_threshold.kl_mean, ppo_adaptive_extra.lrs_an_misses_threshold.kl_mean]
    revised_after_results: *rev_new
  - id: ppo_adaptive_extra.kl_cutoff_fewer_violations_than_kl_stop.kl_above
    section: §4.3 (Fig. adaptive2KL)
    quote: *holds
    scope: each
    scope_words: "manages to uphold the desired threshold"
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an+kl_stop
    metric: kl_above
    expect: less
    revised_after_results: *rev_kl
  - id: ppo_adaptive_extra.kl_cutoff_fewer_violations_than_grad_clip.kl_above
    section: §4.3 (Fig. adaptive2KL)
    quote: *holds
    scope: each
    scope_words: "manages to uphold the desired threshold"
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: lrs+an+grad_clip
    metric: kl_above
    expect: less
    revised_after_results: *rev_kl
  - id: ppo_adaptive_extra.kl_stop_raises_mean_kl.kl_mean
    section: §4.3 (Fig. adaptive2KL)
    quote: "KL-Stopping even increases the average KL-Divergence by not allowing the clipped objective to optimize over enough epochs."
    scope: each
    scope_words: "KL-Stopping even increases the average KL-Divergence"
    study: ppo_adaptive_extra
    a: lrs+an+kl_stop
    b: lrs+an
    metric: kl_mean
    expect: greater
    revised_after_results: *rev_kl
  - id: ppo_adaptive_extra.combination_beats_vanilla.final
    section: §4.3, §5
    quote: &vanilla "In general, it can be seen that without these techniques, PPO is unable to solve the benchmark tasks. State-of-the-art performance is achievable only with the right combination of methods."
    scope: mean
    scope_words: "In general"
    study: ppo_adaptive_extra
    a: lrs+an+kl_cutoff
    b: none
    metric: final
    expect: greater
    note: The recommended combination (LRS, AN, KL-Cutoff) against vanilla PPO (the `none` arm, shared with ppo_adaptive).
    revised_after_results: *rev_new

  # --- §4 the paper's criterion for every effect ----------------------------------------------
  - id: experiments.all_effects_above_two_sd
    section: §4
    quote: "We run each algorithm for ten different seeds and report the mean performance. [...] All observed effects have an effect size larger than two standard deviations, hence indicate strong evidence for these effects."
    two_sd_of: paper
    note: Over the supported directional claims on runs, each on the tasks its scope names (descriptive; the paper's own criterion, |diff| > 2 sqrt((s1² + s2²) / 2)).
    revised_after_results: *rev_new

  # --- §5 conclusions (composites of the contrasts above, plus what they need) ----------------
  - id: sac_init.orthogonal_not_worse_than_lecun.final
    section: §5
    quote: &orthbest "Currently, Orthogonal initialization provides the best results and can be used for any architecture."
    scope: each
    scope_words: &orthbestw "Orthogonal initialization provides the best results"
    study: sac_init
    a: orthogonal
    b: naive
    metric: final
    expect: not_less
    revised_after_results: *rev_equiv
  - id: trpo_init.orthogonal_not_worse_than_lecun.final
    section: §5
    quote: *orthbest
    scope: each
    scope_words: *orthbestw
    study: trpo_init
    a: orthogonal
    b: naive
    metric: final
    expect: not_less
    revised_after_results: *rev_equiv
  - id: trpo_init.orthogonal_not_worse_than_xavier.final
    section: §5
    quote: *orthbest
    scope: each
    scope_words: *orthbestw
    study: trpo_init
    a: orthogonal
    b: xavier
    metric: final
    expect: not_less
    revised_after_results: *rev_equiv
  - id: conclusion.orthogonal_best_overall
    section: §5
    quote: *orthbest
    all_of: [td3_init.orthogonal_beats_lecun.final, td3_init.orthogonal_beats_kaiming.final,
             sac_init.kaiming_below_orthogonal.final, sac_init.orthogonal_not_worse_than_lecun.final,
             trpo_init.orthogonal_not_worse_than_lecun.final, trpo_init.orthogonal_not_worse_than_xavier.final]
  - id: td3_norm.normalisation_no_gain.final
    section: §5
    quote: &normconc "Input normalization improved the performance of TRPO, but could not do so for TD3 and SAC."
    scope: each
    scope_words: &normconcw "could not do so for TD3 and SAC"
    study: td3_norm
    a: none
    b: obs
    metric: final
    expect: not_less
    note: '"could not do so": no gain on any task (non-inferiority of the plain inputs), weaker than §4.2''s "decreases".'
    revised_after_results: *rev_equiv
  - id: sac_norm.normalisation_no_gain.final
    section: §5
    quote: *normconc
    scope: each
    scope_words: *normconcw
    study: sac_norm
    a: none
    b: obs
    metric: final
    expect: not_less
    revised_after_results: *rev_equiv
  - id: conclusion.normalisation_helps_trpo_not_q_learning
    section: §5
    quote: *normconc
    all_of: [trpo_norm.normalisation_helps_complex_tasks.final, td3_norm.normalisation_no_gain.final, sac_norm.normalisation_no_gain.final]
    note: '"improved the performance of TRPO" summarises §4.2, which names the tasks: the complex ones.'
    revised_after_results: "2026-12-19: TRPO's part is §4.2's claim on the complex tasks (was a separate claim over the mean of every task). Why: an audit of the registry against the paper's wording."
  - id: conclusion.ppo_needs_adaptive_techniques
    section: §4.3, §5
    quote: "In general, it can be seen that without these techniques, PPO is unable to solve the benchmark tasks. [...] Our experiments show that the algorithm could not achieve state-of-the-art performance without such methods."
    all_of: [ppo_adaptive.lrs_an_beats_vanilla.final, ppo_adaptive_extra.combination_beats_vanilla.final]
    revised_after_results: "2026-12-19: adds vanilla PPO against the recommended combination (ppo_adaptive_extra now has the vanilla arm). Why: an audit of the registry against the paper's wording."
  - id: conclusion.best_ppo_combination
    section: §5
    quote: *best
    all_of: [ppo_adaptive_extra.kl_cutoff_not_worse.final, ppo_adaptive_extra.kl_cutoff_beats_kl_stop.final,
             ppo_adaptive_extra.kl_cutoff_beats_grad_clip.final]

  # --- the project's own claims (beyond the paper; counted apart) ------------------------------
  # bfloat16 changes nothing that matters (docs/performance.md, "bfloat16"). The margin is the
  # returns' minimum effect (5% of dm_control's [0, 1000]).
  - id: precision.td3_bfloat16_equivalent.final
    section: beyond the paper (docs/performance.md)
    quote: &bf16 "bfloat16 off-policy training proven harmless by our own statistics (the cost issue: a default changes only if equivalence holds)"
    origin: project
    scope: each
    scope_words: &bf16w "proven harmless"
    study: precision_td3_sac
    a: {algo: td3, algo.precision: bfloat16}
    b: {algo: td3, algo.precision: float32}
    metric: final
    expect: equivalent
    figure: precision_td3_curves
    revised_after_results: *rev_origin
  - id: precision.td3_bfloat16_equivalent.auc
    section: beyond the paper (docs/performance.md)
    quote: *bf16
    origin: project
    scope: each
    scope_words: *bf16w
    study: precision_td3_sac
    a: {algo: td3, algo.precision: bfloat16}
    b: {algo: td3, algo.precision: float32}
    metric: auc
    expect: equivalent
    figure: precision_td3_curves
    revised_after_results: *rev_origin
  - id: precision.sac_bfloat16_equivalent.final
    section: beyond the paper (docs/performance.md)
    quote: *bf16
    origin: project
    scope: each
    scope_words: *bf16w
    study: precision_td3_sac
    a: {algo: sac, algo.precision: bfloat16}
    b: {algo: sac, algo.precision: float32}
    metric: final
    expect: equivalent
    figure: precision_sac_curves
    revised_after_results: *rev_origin
  - id: precision.sac_bfloat16_equivalent.auc
    section: beyond the paper (docs/performance.md)
    quote: *bf16
    origin: project
    scope: each
    scope_words: *bf16w
    study: precision_td3_sac
    a: {algo: sac, algo.precision: bfloat16}
    b: {algo: sac, algo.precision: float32}
    metric: auc
    expect: equivalent
    figure: precision_sac_curves
    revised_after_results: *rev_origin
  - id: precision.bfloat16_harmless
    section: beyond the paper (docs/performance.md)
    quote: *bf16
    origin: project
    all_of: [precision.td3_bfloat16_equivalent.final, precision.td3_bfloat16_equivalent.auc,
             precision.sac_bfloat16_equivalent.final, precision.sac_bfloat16_equivalent.auc]
    revised_after_results: *rev_origin
