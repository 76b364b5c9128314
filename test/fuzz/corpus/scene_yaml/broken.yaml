terrain: [unclosed
  vents: {
