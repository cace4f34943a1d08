# RouteFinder-protocol validation set: N = 100, every instance drawn uniformly from the 16 seen
# variants (mixed-batch style), seed 4321 as RouteFinder's validation files.
seed: 4321
env:
  protocol: routefinder
  size: 100
  variants: [CVRP, OVRP, VRPB, VRPL, VRPTW, OVRPTW, OVRPB, OVRPL, VRPBL, VRPBTW, VRPLTW, OVRPBL, OVRPBTW, OVRPLTW, VRPBLTW, OVRPBLTW]
