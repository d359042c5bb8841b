scenario: fire-2
trials: 1
iterations: 5
overrides:
  Use extinguisher: {epsilon: 0.1}
  bomb: {a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]}
  b1: &a1 [*a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0]
  b2: &a2 [*a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1]
  b3: &a3 [*a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2]
  b4: &a4 [*a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3]
  b5: &a5 [*a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4]
  b6: &a6 [*a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5]
  b7: &a7 [*a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6]
  b8: &a8 [*a7, *a7, *a7, *a7, *a7, *a7, *a7, *a7, *a7]
  b9: &a9 [*a8, *a8, *a8, *a8, *a8, *a8, *a8, *a8, *a8]
  b10: &a10 [*a9, *a9, *a9, *a9, *a9, *a9, *a9, *a9, *a9]
  b11: &a11 [*a10, *a10, *a10, *a10, *a10, *a10, *a10, *a10, *a10]
