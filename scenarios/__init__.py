"""The paper's three scenarios as scenario files (``cycloid.toml``, ``polynomial.toml``,
``circle.toml``) and ``ice-patch.toml`` (the cycloid with an ice patch across its middle),
shipped as the package data ``ttwr_mj.scenarios``."""
