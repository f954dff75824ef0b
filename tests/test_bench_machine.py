"""The pipeline-time benchmark records the machine its seconds come from: the CPU model, the flags that decide
matmul speed, and what ``precision: auto`` resolves to there."""
import torch

from bench.pipeline_time import machine_record

ON_CPU = not torch.cuda.is_available()

AVX2_ONLY = "processor\t: 0\nmodel name\t: AMD EPYC\nflags\t\t: fpu sse2 avx fma avx2 bmi2\n"
AMX = "model name\t: Intel Xeon\nflags\t\t: sse2 avx2 avx512f avx512_bf16 amx_bf16 amx_tile\n"


def test_record_names_model_and_matmul_flags(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text(AMX)
    record = machine_record(info)
    assert record["cpu_model"] == "Intel Xeon"
    assert record["cpu_flags"] == ["amx_bf16", "avx2", "avx512_bf16", "avx512f"]   # amx_tile is not one of them
    assert record["precision_auto"] == "bf16" or not ON_CPU      # native bf16 matmuls
    info.write_text(AVX2_ONLY)
    record = machine_record(info)
    assert record["cpu_model"] == "AMD EPYC"
    assert record["cpu_flags"] == ["avx2"]
    assert record["precision_auto"] == "fp32" or not ON_CPU      # torch would emulate bf16: slower than fp32


def test_record_survives_a_missing_cpuinfo(tmp_path):
    record = machine_record(tmp_path / "absent")
    assert record["cpu_flags"] == [] and record["cpu_model"]
    assert record["precision_auto"] == "fp32" or not ON_CPU


def test_time_to_psnr_rows_name_their_machine_or_say_it_was_not_recorded():
    from bench.time_to_psnr import machine_label
    assert machine_label({"cpu_flags": ["amx_bf16", "avx2", "avx512f"], "precision_auto": "bf16"}) == "AMX, bf16"
    assert machine_label({"cpu_flags": ["avx2"], "precision_auto": "fp32"}) == "AVX2, fp32"
    assert machine_label({"psnr": 25.0}) == "not recorded"


def test_the_run_records_the_precision_its_params_set(tmp_path):
    from bench.pipeline_time import precision_record
    params = tmp_path / "params.yaml"
    params.write_text("nerf:\n  train: {precision: auto}\neval_static:\n  precision: auto\n")
    assert precision_record(params, "bf16") == "bf16"                   # every key left to auto: what auto picks
    params.write_text("nerf:\n  train: {precision: fp32}\neval_static:\n  precision: fp32\n")
    assert precision_record(params, "bf16") == "fp32"                   # pinned everywhere (the AVX2-kernel runs)
    params.write_text("a: {precision: fp32}\nb: [{precision: auto}]\n")
    assert precision_record(params, "bf16") == "mixed: bf16, fp32"


def test_the_speed_table_names_pinned_kernels_and_precision():
    from nerfpipe.pipeline.readme import speed_table
    rec = {"date": "2026-12-24", "cpu_model": "AMD EPYC", "precision_auto": "bf16", "precision": "fp32",
           "aten_cpu_capability": "avx2", "total_seconds": 60.0, "families": {}}
    assert "| AMD EPYC, fp32 on AVX2 kernels |" in speed_table([("emulated", rec)])
