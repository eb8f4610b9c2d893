"""What people look at: figures (matplotlib, Agg), tables (markdown, CSV) and offscreen
videos (MuJoCo's renderer, mediapy)."""
