"""Environment settings that make CPU reruns bit-identical; torch-free, so nerfpipe can set them before torch loads.

MKL's dynamic threading (on by default) may run a matmul with fewer threads when the machine is busy, which changes
its reduction order. MKL's AVX-512 path for fp32 matmuls is not run-to-run reproducible on this CPU even with a
fixed thread team: the same 2D fit gave one of two PSNRs from one process to the next, and one D-NeRF pretraining
ended 2 dB apart (README, "Known limitations"). Its AVX2 path in strict mode gave the same bits in every run; it
costs a step 0-35 % here, and ``MKL_CBWR=AUTO`` in the environment gives MKL its own path back."""
REPRODUCIBLE_ENV = {"MKL_DYNAMIC": "FALSE", "OMP_DYNAMIC": "FALSE", "MKL_CBWR": "AVX2,STRICT"}
