# Validation/test instances of the MVMoE protocol (nco-gen --config ...): N = 50, seed as the
# official generate_data.py (whose CUDA stream cannot be replayed on a CPU, so the instances
# differ from the published files; the distribution is the same).
seed: 2025
env:
  protocol: mvmoe
  size: 50
  variants: [CVRP]
