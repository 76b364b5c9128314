terrain: {file: dem.asc}
vents: [{id: a, x: .nan, y: 2.0, rate: -1}]
duration: -5
