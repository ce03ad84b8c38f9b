"""Group guidance (thesis chapter 9)."""
