"""Strategy tiers. Installed as ``evoframework.strategies``; each tier is one sub-package."""
