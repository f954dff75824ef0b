# Named sweeps for `make sweep NAME=<name> [JOBS=1]`: one DVC experiment per combination of the `set` overrides
# (DVC's `-S` with comma-separated values), queued with `dvc exp run --queue`, run with `dvc exp run --run-all`,
# and tabulated into reports/tables/sweep_<name>.csv (the report includes it). Each value is checked against
# params.yaml's rules before anything is queued.
mse_exponent:               # report Sec. 5: how strongly the MSE map guides (0 = uniform, 1 = proportional to MSE)
  target: eval_finetune
  set: ["weightmaps.mse.exponent=0.2,0.8"]
mse_floor:                  # instant-ngp's uniform floor under the error map
  target: eval_finetune
  set: ["finetune.mse.uniform_fraction=0.25,0.5"]
delta_mix:                  # report Sec. 6: the share of each batch drawn inside the moving-region mask
  target: eval_finetune
  set: ["finetune.delta.mix=0.25,0.75"]
