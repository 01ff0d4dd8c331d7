"""Problem families. Installed as ``evoframework.problems``; each family is one sub-package."""
