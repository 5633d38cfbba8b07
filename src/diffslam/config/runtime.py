"""Parameters of where and how to run: device, number of processes, mixed precision, threads, parallel jobs,
and the CPU pin (`cpu_isa`: one instruction-set level for every numeric library; `diffslam.cpu_pin`).

`nproc > 1` makes `diffslam train ...` re-execute itself under `torchrun --standalone --nproc_per_node
nproc` (see `diffslam.train.launch`), one process per GPU (or per CPU share with gloo); each process trains on
its share of every global batch (global batch = nproc x the model's `training.batch_size`).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from diffslam.config.base import Section
from diffslam.cpu_pin import CPU_LEVELS, DEFAULT_LEVEL, check_threads, resolve


class RuntimeParams(Section):
    """Where training runs; nproc > 1: `diffslam train` re-executes under torchrun.

    device:          auto (CUDA when available, else CPU), cpu or cuda (each process takes cuda:LOCAL_RANK).
    nproc:           training processes on this machine; > 1 launches torchrun (gloo on CPU, nccl on CUDA).
    mixed_precision: bfloat16 autocast of the loss computation on CUDA (the SLAM loss stays float32);
                     ignored, with a warning, on CPU.
    threads:         torch / OpenMP / MKL / OpenBLAS threads per process. null: 1 under the CPU pin (reductions in
                     the same order on every machine), the libraries' default with `cpu_isa: native`.
    jobs:            commands a `diffslam jobs` stage runs at once (the variants or seeds it trains); auto:
                     all of them on CPU, sharing the cores, and one after the other on CUDA or with nproc > 1
                     (`diffslam.train.jobs`); an integer caps the number at once. It caps, too, the
                     independent pieces one command runs side by side under the pin (gamma candidates, ablation
                     runs, Table 3's KISS-ICP sequences: `diffslam.workers`).
    cpu_isa:         the instruction-set level numpy, torch, oneDNN, MKL, OpenBLAS and numba run at in every
                     `diffslam` process, set by the command line's entry before they load (`diffslam.cpu_pin`):
                     avx2 (the same bits on every x86-64 CPU that has AVX2; a CPU without it gets an error naming
                     it) or native (the pin off: the machine's own kernels, faster where it has more, other bits).
    """

    device: Literal["auto", "cpu", "cuda"] = Field("auto", description="auto | cpu | cuda")
    nproc: int = Field(1, ge=1, description="processes on this machine (one per GPU); global batch = nproc x "
                       "batch_size")
    mixed_precision: bool = Field(False, description="bfloat16 autocast on CUDA (SLAM loss stays float32)")
    threads: int | None = Field(None, description="torch/OpenMP/MKL threads per process (null: 1 under cpu_isa "
                                "avx2; the default if native)")
    jobs: Literal["auto"] | int = Field("auto", description="commands a stage (or a command's pieces) runs at "
                                        "once: auto (all on CPU; 1 on CUDA) | N")
    cpu_isa: Literal[CPU_LEVELS] = Field(DEFAULT_LEVEL, description="avx2: every library at AVX2, the same bits "
                                         "on every x86-64 CPU | native: the pin off (other bits)")

    @property
    def fixed_threads(self) -> int | None:
        """Threads every process of a run uses: `threads`, else the pin's (None: unpinned, the default)."""
        return resolve(self.cpu_isa, self.threads).threads

    @field_validator("threads", mode="before")
    @classmethod
    def _null_or_positive(cls, value: object) -> object:
        return check_threads(value)  # the pin's rule, which reads the key before this model does

    @field_validator("jobs", mode="before")
    @classmethod
    def _auto_or_positive(cls, value: object) -> object:
        if value == "auto" or (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
            return value
        raise ValueError(f"must be 'auto' or a whole number >= 1, not {value!r}")
