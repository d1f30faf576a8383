"""Runnable demonstrations of the paper's scenarios; each module has run(out_dir, seed=...) -> lines."""
