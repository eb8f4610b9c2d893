"""Studies, each read as compute -> verdicts -> figures and markdown: the validation of the
paper's scenarios, the optimal mu, the paper's figures and claims, the friction sweep."""
