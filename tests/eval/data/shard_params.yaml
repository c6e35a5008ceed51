# A small convergence-domain sweep for the shard test (tests/eval/shards.sh): 8 starts, short runs.
seed: 3
rig:
  asset: book
  width: 320
  height: 240
  focal: 300
  z_ref_mm: 130
  noise_sigma: 1.0
  verification_views: 4
gain: 0.25
iterations: 60
domain_starts: 8
domain_translation_mm: 60
domain_tilt_deg: 20
domain_roll_deg: 90
