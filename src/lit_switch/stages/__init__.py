"""The stages the commands and the paper jobs compose: what two pipelines share sits here, below them."""
