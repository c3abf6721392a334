"""The service's settings, from the environment (prefix ``WCSPH_``) or given directly in tests."""
from __future__ import annotations

import shlex
from pathlib import Path
from typing import Literal

from pydantic import Field, SecretStr, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from jobs.launchers.local import default_mpiexec, default_solver_command
from jobs.launchers.slurm import minutes


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="WCSPH_", extra="ignore")

    data: Path = Field(Path("./var"), description="data directory: the job database and job folders")
    api_token: SecretStr | None = Field(None, description="bearer token every endpoint but /health needs")
    max_concurrent: int | None = Field(None, ge=1, description="jobs run at once (default cores // 2)")
    max_ranks: int = Field(4, ge=1, description="most MPI ranks one job may ask for")
    max_particles: int = Field(250_000, ge=0, description="most particles one job may have (0: no limit)")
    max_steps: int = Field(0, ge=0, description="most time steps one job may run (0: no limit)")
    max_request_bytes: int = Field(65_536, ge=1024, description="largest request body accepted")
    mpiexec: str = Field(default_factory=default_mpiexec,
                         description="the mpiexec command; empty: run the solver directly (1 rank)")
    solver_command: str = Field(default_factory=default_solver_command,
                                description="the `wcsph` command the launcher runs")
    launcher: Literal["local", "slurm"] = Field("local", description="run jobs here, or through sbatch")
    slurm_partition: str | None = Field(None, description="sbatch --partition (default: the cluster's)")
    slurm_time_limit: str | None = Field(None, description="sbatch --time: minutes or D-HH:MM:SS")
    slurm_options: str = Field("", description="more sbatch arguments, split as a shell would")
    slurm_poll_interval: float = Field(2.0, gt=0, description="seconds between asking Slurm about a job")
    cancel_grace: float = Field(3.0, gt=0, description="seconds between SIGTERM and SIGKILL on cancel")
    poll_interval: float = Field(0.2, gt=0, description="seconds between looks at running jobs")

    @field_validator("api_token", "max_concurrent", "slurm_partition", "slurm_time_limit",
                     mode="before")
    @classmethod
    def _empty_is_unset(cls, value):  # compose passes unset variables through as ""
        return None if value in ("", None) else value

    @field_validator("slurm_time_limit")
    @classmethod
    def _slurm_time(cls, value):  # refused at start-up, not at each job's sbatch
        if value is not None:
            minutes(value)
        return value

    def token(self) -> str | None:
        return None if self.api_token is None else self.api_token.get_secret_value()

    def mpiexec_argv(self) -> list[str]:
        return shlex.split(self.mpiexec)

    def solver_argv(self) -> list[str]:
        return shlex.split(self.solver_command)

    def slurm_options_argv(self) -> list[str]:
        return shlex.split(self.slurm_options)
