# Global settings. Every other configs/*.yaml and configs/components/*.yaml adds its own keys;
# configs/presets/<preset>.yaml is merged on top, then the command line (key=value).
preset: default        # smoke | default | paper (alias on the command line: experiment=...)
seed: 0                # fixes a dataset and a CPU training run
workers: 0             # processes for generation, expert evaluation, pretraining (components side by side), and the
                       # CPUs of paper's local Ray (jobs side by side; not with RAY_ADDRESS); 0 = all cores
paths:
  data: data           # generated datasets live in ${paths.data}/<preset> (relative to the project root)
  mlruns: mlruns       # MLflow tracking DB (sqlite) and artifacts; MLFLOW_TRACKING_URI overrides
