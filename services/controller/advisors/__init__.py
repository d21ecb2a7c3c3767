"""Tier-3 Advisors: each returns raw values for the candidates, or None to abstain.
Normalisation to [0, 10], the sum and tie-breaking belong to the decision cycle."""
