# The three scales of every recipe, in one place (read by recipes/registry.py, which the Snakefile
# and the plot scripts share). Change a number here and `snakemake` re-plans.
#
# Units: durations in s of simulated time; `strain` in rad of relative wall rotation, so a sweep
# over V = |top.omega - bottom.omega| runs each point for strain / V seconds (clamped to
# [min_duration, max_duration]). The cost of an event-driven run grows with the velocities, i.e.
# about with V x duration, so equal strain means roughly equal cost per sweep point.
#
# Per scale:
#   steady_fraction   the analyses take the last fraction of each run as its steady state
#   profile_window    output.profile_window (s); 0 = duration / profile_windows
#   profile_windows   profile windows per run when profile_window = 0 (>= 12: one per transient)
#   checkpoint_wall   run.checkpoint_wall (s of wall clock between checkpoints)
#   runtime           the longest Slurm time limit a simulation job may ask for (min): each job
#                     asks for its predicted time (recipes/cost.py, docs/cost.md), and one that
#                     would take longer runs as resumed segments; analyses and plots get less
#   recipes           the per-figure parameters (see docs/recipes.md for what each one varies)

smoke:   # seconds per recipe; used by tests/test_recipes.cpp. Physics is not meaningful here.
  steady_fraction: 0.5
  profile_window: 0
  profile_windows: 24
  checkpoint_wall: 600
  runtime: 30
  recipes:
    gb:        {duration: 0.2}
    wide_01:   {duration: 0.05}
    bnosh1:    {V: [1, 35], strain: 1, min_duration: 0.03, max_duration: 0.3}
    bnosh3:    {V: [5, 35], strain: 1, min_duration: 0.03, max_duration: 0.3}
    bnosh4:    {mu: [0.6, 0.9], duration: 0.2, meta_window: [0.02, 0.06]}
    bnosh5:    {mu: [0.6, 0.9]}
    mu0.45:    {V: [5, 20], mu_bottom: [0.25, 0.9], duration: 0.15}
    nosh:      {epsilon: [0.6, 0.9], beta0: [0.0, 0.9], mu: [0.1, 0.9], duration: 0.1}
    bsh:       {A: [0.5, 1.0], omega: [115, 230], duration: 0.1}
    bsw:       {duration: 0.1}
    rms1:      {sectors: "2,4,8,16,32,63,126,252", dts: "0.01Tw,0.1Tw,1Tw"}
    time_sig:  {signal: 2.0, max_lag: 0.05}
    f_base_02: {duration: 0.2, samples: 50}
    f_03:      {}
    cp_bw:     {V: [5, 20], strain: 2, min_duration: 0.1, max_duration: 0.3}
    bagnold01: {V: [5, 10, 20], strain: 2, min_duration: 0.1, max_duration: 0.3}
    cv:        {V: [5, 10, 20], nu: [0.4, {nu: 0.5, strain: 0.3, max_duration: 0.05}], strain: 1, min_duration: 0.02, max_duration: 0.2}
    gb_conf:   {duration: 0.01}
    fsensors:  {duration: 0.02, sectors: 16}

quick:   # minutes per recipe on a laptop core: qualitatively right, noisy
  steady_fraction: 0.25
  profile_window: 0
  profile_windows: 48
  checkpoint_wall: 300
  runtime: 120
  recipes:
    gb:        {duration: 20}
    wide_01:   {duration: 10}
    bnosh1:    {V: [2, 10, 35], strain: 250, min_duration: 3, max_duration: 125}
    bnosh3:    {V: [2, 5, 10, 20, 35], strain: 250, min_duration: 3, max_duration: 125}
    bnosh4:    {mu: [0.45, 0.5, 0.6, 0.7, 0.9], duration: 60, meta_window: [4, 8]}
    bnosh5:    {mu: [0.5, 0.6, 0.7, 0.9]}
    mu0.45:    {V: [5, 10, 20], mu_bottom: [0.25, 0.45, 0.9], duration: 90}
    nosh:      {epsilon: [0.6, 0.9], beta0: [0.0, 0.5, 0.9], mu: [0.1, 0.3, 0.5, 0.9], duration: 20}
    bsh:       {A: [0.5, 1.0, 1.5, 2.0], omega: [115, 230, 345, 460], duration: 10}
    bsw:       {duration: 10}
    rms1:      {sectors: "2-252", dts: "0.01Tw,0.04Tw,0.1Tw,1Tw,10Tw,20Tw"}
    time_sig:  {signal: 2.0, max_lag: 0.2}
    f_base_02: {duration: 20, samples: 50}
    f_03:      {}
    cp_bw:     {V: [1, 2.5, 5, 10, 20, 35], strain: 150, min_duration: 4, max_duration: 60}
    bagnold01: {V: [1, 2.5, 5, 10, 20, 35], strain: 150, min_duration: 4, max_duration: 60}
    cv:        {V: [2.5, 5, 10, 20, 35], nu: [0.4, {nu: 0.5, V: [2.5, 5, 10], strain: 5, min_duration: 0.5}], strain: 100, min_duration: 3, max_duration: 40}
    gb_conf:   {duration: 0.01}
    fsensors:  {duration: 0.02, sectors: 16}

paper:   # the paper's durations and sweep points (cluster scale: hours of CPU, ~0.3 TB of run files; recipes/cost.py)
  steady_fraction: 0.25
  profile_window: 0.5          # t_p of the paper
  profile_windows: 48
  checkpoint_wall: 600
  runtime: 1440
  recipes:
    gb:        {duration: 40}
    wide_01:   {duration: 80}
    bnosh1:    {V: [0.1, 1, 35], strain: 500, min_duration: 20, max_duration: 5000}
    bnosh3:    {V: [0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 35], strain: 500, min_duration: 20, max_duration: 5000}
    bnosh4:    {mu: [0.4, 0.45, 0.5, 0.55, 0.6, 0.7, 0.8, 0.9], duration: 300, meta_window: [25, 35]}
    bnosh5:    {mu: [0.45, 0.5, 0.6, 0.7]}
    mu0.45:    {V: [5, 10, 20], mu_bottom: [0.25, 0.45, 0.9], duration: 200}
    nosh:      {epsilon: [0.6, 0.7, 0.8, 0.9], beta0: [0.0, 0.3, 0.6, 0.9], mu: [0.0, 0.1, 0.2, 0.3, 0.4, 0.6, 0.9], duration: 300}
    bsh:       {A: [0.25, 0.5, 1.0, 1.5, 2.0, 2.5], omega: [57.5, 115, 230, 345, 460], duration: 40}
    bsw:       {duration: 40}
    rms1:      {sectors: "2-252", dts: "0.01Tw,0.04Tw,0.1Tw,1Tw,10Tw,20Tw"}
    time_sig:  {signal: 2.0, max_lag: 0.2}
    f_base_02: {duration: 60, samples: 50}
    f_03:      {}
    cp_bw:     {V: [1, 2.5, 5, 10, 20, 35], strain: 1000, min_duration: 30, max_duration: 200}
    bagnold01: {V: [1, 2.5, 5, 10, 20, 35], strain: 1000, min_duration: 30, max_duration: 200}
    cv:        {V: [1, 2.5, 5, 10, 20, 35], nu: [0.4, 0.5], strain: 500, min_duration: 25, max_duration: 100}
    gb_conf:   {duration: 0.01}
    fsensors:  {duration: 0.02, sectors: 16}
