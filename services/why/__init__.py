"""Why: natural-language explanations of SemaFORR decisions (Korpan et al. 2017)."""
