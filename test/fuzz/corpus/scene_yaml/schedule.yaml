terrain: {file: dem.asc}
vents:
  - {id: a, x: 1.0, y: 2.0, rate: [[0, 5.0], [600, 0.0]]}
duration: 600
solver: {backend: cpu, particle_spacing: auto}
