"""The paper's three scenarios as scenario files (``cycloid.toml``, ``polynomial.toml``,
``circle.toml``), shipped as the package data ``ttwr_mj.scenarios``."""
