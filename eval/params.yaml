# Parameters of siftservo-eval (docs/report.md). `--quick` applies the `quick:` overrides.
seed: 1
rig:
  asset: book          # the generated asset whose top face is the planar target
  width: 320
  height: 240
  focal: 300           # px
  z_ref_mm: 130        # the paper's reference distance
  noise_sigma: 1.0     # grey levels
  pixel_samples: 1     # per pixel and axis: 1 the pixel centre (the rig's parts as measured);
                       # the scenario-based parts (objects, moving, clutter) use the scene files' 2
  verification_views: 8
gain: 0.25             # share of each feature error removed per step
iterations: 150
gamma_steps: 128       # Fig. 3: -pi..pi in steps of pi/64
table1_tilts_deg: [0, 5, 10, 15, 20, 25, 30]
table1_rolls: 32
distances_mm: [80, 100, 130, 160, 200, 250, 300]
depth_tilts_deg: [0, 10, 20, 30]
tilt_sweep_deg: [0, 10, 20, 30, 40, 50, 60]
domain_starts: 200
domain_translation_mm: 100
domain_tilt_deg: 45
domain_roll_deg: 180
hemisphere_starts: 100           # 11: starts over the view hemisphere
hemisphere_max_tilt_deg: 70
hemisphere_min_distance: 0.7     # times the reference distance
hemisphere_max_distance: 2.5
hidden_shares: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
total_occlusion_lengths: [0, 5, 10, 20, 30, 40]
compute_frames: 30
pipeline_domain_starts: 50       # 9: starts of the domain run through both pipelines
matching_frames: 20              # 10: noisy frames per pose for the geometric-check ablation
matching_hidden_shares: [0.0, 0.5, 0.6, 0.7]
object_starts: 4                 # 13: seeded starts per object
roll_step_deg: 15                # 12: rolls -180 ... 180 deg in these steps (a divisor of 180)
moving_speeds_mm_s: [0, 20, 40, 60]  # 14: conveyor speeds
moving_starts: 10                # 14: seeded starts per speed, with and without feedforward
clutter_trays: 20                # 15: seeded trays to clear
clutter_min_objects: 6           # 15: objects per tray, drawn in [min, max]
clutter_max_objects: 10
quick:
  gamma_steps: 32
  table1_rolls: 8
  table1_tilts_deg: [0, 15, 30]
  distances_mm: [100, 130, 200]
  depth_tilts_deg: [0, 20]
  tilt_sweep_deg: [0, 30, 60]
  domain_starts: 4
  hemisphere_starts: 4
  hidden_shares: [0.0, 0.5, 0.8]
  total_occlusion_lengths: [0, 20, 40]
  iterations: 90
  compute_frames: 10
  pipeline_domain_starts: 4
  matching_frames: 5
  matching_hidden_shares: [0.6]
  object_starts: 1
  roll_step_deg: 90
  moving_speeds_mm_s: [0, 40]
  moving_starts: 2
  clutter_trays: 2
  clutter_min_objects: 6
  clutter_max_objects: 6
