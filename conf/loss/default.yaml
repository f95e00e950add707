# total = w_imit * sum(imitation terms) + w_env * sum(environment terms)
w_imit: 1.0
w_env: 1.0
imitation_dropout_p: 0.0   # per-example probability that w_imit is 0 (M4: 0.5)
# Per-term weights (chauffeurnet/losses.py LossWeights documents the defaults), e.g.
# +loss.terms.geometry=50
terms: {}
