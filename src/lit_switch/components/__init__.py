"""One LightningModule per learned part: skill_vae, distance, gcbc, bc, classifier."""
