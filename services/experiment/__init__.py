"""The paper's evaluation: a whole-system run over a world's targets, and its report."""
