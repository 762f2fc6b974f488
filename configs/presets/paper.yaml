# The paper's scale (Table 7 step counts); data as the default (the original data had 567 demos).
data:
  play:
    demos: 600
    sets: 24
  targets:
    demos: 10
