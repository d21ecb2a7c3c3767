"""The controller service: SemaFORR's decision cycle (tier 1 and the tier-3 vote), the target
list and the decision log (docs/semaforr.md)."""
