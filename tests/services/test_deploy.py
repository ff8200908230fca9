"""Deployment files, validated offline (no Docker engine, no cluster here): the compose file
against the Compose Specification schema that check-jsonschema bundles, the Kubernetes
manifests with kubernetes-validate (built-in kinds, strict: unknown fields are errors; the
KubeRay RayCluster's pod templates as core/v1 PodTemplates), and the cross-file facts that a
schema cannot see (one image, one Ray token, settings that exist, commands that parse)."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import kubernetes_validate
import pytest
import yaml
from pydantic import AliasChoices

from services.cli import build_parser
from services.settings import Settings

ROOT = Path(__file__).resolve().parents[2]
COMPOSE = ROOT / "docker-compose.yml"
K8S = ROOT / "deploy" / "k8s"
IMAGE = "robopool:0.1.0"
RAY_ENV = ("RAY_AUTH_MODE", "RAY_AUTH_TOKEN")
ROBOPOOL_SERVICES = ("api", "ray-head", "ray-worker", "bridge")
K8S_VERSION = kubernetes_validate.latest_version()
INTERPOLATION = re.compile(r"\$\{(\w+)(?::?[?-][^}]*)?\}")


def compose() -> dict[str, Any]:
    return yaml.safe_load(COMPOSE.read_text())


def k8s_docs() -> list[dict[str, Any]]:
    docs = []
    for path in sorted(K8S.glob("*.yaml")):
        docs += [d for d in yaml.safe_load_all(path.read_text()) if d]
    return docs


def check_compose_schema(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "check_jsonschema", "--builtin-schema", "vendor.compose-spec", str(path)],
        check=False, capture_output=True, text=True, timeout=120,
    )


def command_parses(argv: list[str]) -> None:
    """The CLI accepts ``argv`` (argparse exits on an unknown command or flag)."""
    build_parser().parse_args(argv)


def registered_commands() -> set[str]:
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    return set(sub.choices)


# ---------------------------------------------------------------- compose


def test_compose_file_matches_the_compose_spec(tmp_path: Path) -> None:
    result = check_compose_schema(COMPOSE)
    assert result.returncode == 0, result.stdout + result.stderr
    for service, key, value in (("ray-worker", "deploy", {"replicas": [2]}), ("api", "shm_size", ["2gb"]),
                                ("ray-head", "shm-size", "2gb")):
        broken = compose()
        broken["services"][service][key] = value
        bad = tmp_path / "docker-compose.yml"
        bad.write_text(yaml.safe_dump(broken))
        result = check_compose_schema(bad)
        assert result.returncode == 1 and service in result.stdout and key in result.stdout, (key, result.stdout)


def test_compose_services_share_the_image_and_the_ray_token() -> None:
    services = compose()["services"]
    assert {"api", "ray-head", "ray-worker", "zenoh", "bridge"} <= set(services)
    for name in ROBOPOOL_SERVICES:
        assert services[name]["image"] == IMAGE and services[name]["build"] == ".", name
    ray_auth = {name: {k: services[name]["environment"].get(k) for k in RAY_ENV} for name in ("api", "ray-head", "ray-worker")}
    assert len({tuple(v.values()) for v in ray_auth.values()}) == 1, ray_auth
    assert ray_auth["api"]["RAY_AUTH_MODE"] == "token" and "RAY_AUTH_TOKEN" in ray_auth["api"]["RAY_AUTH_TOKEN"]
    for name in ("ray-head", "ray-worker"):
        assert services[name]["shm_size"], name  # the object store lives in /dev/shm
    worker = services["ray-worker"]
    assert "container_name" not in worker and "ports" not in worker  # `--scale ray-worker=N` works
    head_port = next(a for a in services["ray-head"]["entrypoint"] if a.startswith("--port=")).split("=")[1]
    assert f"--address=ray-head:{head_port}" in worker["entrypoint"]
    assert services["api"]["environment"]["ROBOPOOL_RAY_ADDRESS"] == f"ray-head:{head_port}"
    assert services["zenoh"]["image"].startswith("eclipse/zenoh:")
    assert services["bridge"]["environment"]["ROBOPOOL_ZENOH_CONNECT"].endswith(":7447")


def settings_classes() -> dict[str, type]:
    """Which settings class reads the ROBOPOOL_* variables of each prefix."""
    from services.bridge import BridgeSettings
    from services.settings import ZenohSettings

    return {"ROBOPOOL_BRIDGE_": BridgeSettings, "ROBOPOOL_ZENOH_": ZenohSettings, "ROBOPOOL_": Settings}


def env_names(name: str, alias: Any) -> list[str]:
    """The environment variables a settings field reads when it has an alias (or its name)."""
    if isinstance(alias, str):
        return [alias]
    if isinstance(alias, AliasChoices):
        return [c for c in alias.choices if isinstance(c, str)]
    return [name]


def check_settings(env: dict[str, Any], monkeypatch: pytest.MonkeyPatch) -> dict[type, Any]:
    """Every ROBOPOOL_* variable names a setting, and the settings parse from them."""
    classes = settings_classes()
    used = set()
    for key, value in env.items():
        if not key.startswith("ROBOPOOL_"):
            continue
        prefix, cls = next((p, c) for p, c in classes.items() if key.startswith(p))
        field = key.removeprefix(prefix).lower()
        names = {alias.lower() for name, f in cls.model_fields.items() for alias in env_names(name, f.validation_alias)}
        assert field in cls.model_fields or key.lower() in names, f"{key} is not a setting of {cls.__name__}"
        monkeypatch.setenv(key, INTERPOLATION.sub("interpolated-value", str(value)))
        used.add(cls)
    return {cls: cls() for cls in used}


def test_compose_settings_exist_and_parse(monkeypatch: pytest.MonkeyPatch) -> None:
    services = compose()["services"]
    api = check_settings(services["api"]["environment"], monkeypatch)[Settings]
    assert api.backend == "ray" and api.api_token is not None
    for key in [k for k in dict(os.environ) if k.startswith("ROBOPOOL_")]:
        monkeypatch.delenv(key)
    bridge = check_settings(services["bridge"]["environment"], monkeypatch)
    (planner,) = [v for c, v in bridge.items() if c.__name__ == "BridgeSettings"]
    assert planner.planner == "http://api:8000" and planner.api_token is not None
    assert services["api"]["command"][services["api"]["command"].index("--port") + 1] == "8000"


@pytest.mark.parametrize("service", ["api", "bridge"])
def test_compose_commands_parse(service: str) -> None:
    argv = compose()["services"][service]["command"]
    assert argv[0] in registered_commands(), f"compose runs `robopool {argv[0]}`, which the CLI does not have"
    command_parses(argv)


# ---------------------------------------------------------------- kubernetes


def test_k8s_builtin_kinds_validate_strictly() -> None:
    kinds = []
    for doc in k8s_docs():
        if doc["apiVersion"] in ("ray.io/v1", "kustomize.config.k8s.io/v1beta1"):
            continue
        kubernetes_validate.validate(doc, K8S_VERSION, strict=True)
        kinds.append(doc["kind"])
    assert sorted(kinds) == ["Deployment", "Deployment", "Deployment", "PersistentVolumeClaim", "Service", "Service"]


def test_k8s_validation_catches_mistakes() -> None:
    api = next(d for d in k8s_docs() if d["kind"] == "Deployment" and d["metadata"]["name"] == "robopool-api")
    api["spec"]["replicas"] = "one"
    with pytest.raises(kubernetes_validate.ValidationError):
        kubernetes_validate.validate(api, K8S_VERSION, strict=True)
    api["spec"]["replicas"] = 1
    api["spec"]["template"]["spec"]["containers"][0]["imagePullPolcy"] = "Always"  # a typo
    with pytest.raises(kubernetes_validate.ValidationError):
        kubernetes_validate.validate(api, K8S_VERSION, strict=True)


def ray_cluster() -> dict[str, Any]:
    return next(d for d in k8s_docs() if d["kind"] == "RayCluster")


def test_raycluster_pod_templates_validate_and_match() -> None:
    rc = ray_cluster()
    assert rc["apiVersion"] == "ray.io/v1"
    assert re.fullmatch(r"2\.\d+\.\d+", rc["spec"]["rayVersion"])
    groups = [rc["spec"]["headGroupSpec"], *rc["spec"]["workerGroupSpecs"]]
    for group in groups:
        template = {"apiVersion": "v1", "kind": "PodTemplate", "metadata": {"name": "check"}, "template": group["template"]}
        kubernetes_validate.validate(template, K8S_VERSION, strict=True)
        assert all(isinstance(v, str) for v in group["rayStartParams"].values()), "KubeRay wants string params"
        spec = group["template"]["spec"]
        (container,) = spec["containers"]
        assert container["image"] == IMAGE
        assert env_of(container)["RAY_AUTH_MODE"] == "token"
        shm = {v["name"]: v for v in spec["volumes"]}[next(m["name"] for m in container["volumeMounts"] if m["mountPath"] == "/dev/shm")]
        assert shm["emptyDir"]["medium"] == "Memory"
    for worker in rc["spec"]["workerGroupSpecs"]:
        assert 0 <= worker["minReplicas"] <= worker["replicas"] <= worker["maxReplicas"]


def env_of(container: dict[str, Any]) -> dict[str, Any]:
    return {e["name"]: e.get("value", e.get("valueFrom")) for e in container.get("env", [])}


def containers() -> dict[str, dict[str, Any]]:
    """Every container of the manifests by name, RayCluster groups included."""
    out = {}
    for doc in k8s_docs():
        if doc["kind"] == "Deployment":
            templates = [doc["spec"]["template"]]
        elif doc["kind"] == "RayCluster":
            templates = [doc["spec"]["headGroupSpec"]["template"]] + [g["template"] for g in doc["spec"]["workerGroupSpecs"]]
        else:
            continue
        for t in templates:
            out |= {c["name"]: c for c in t["spec"]["containers"]}
    return out


def test_k8s_cross_references(monkeypatch: pytest.MonkeyPatch) -> None:
    docs = k8s_docs()
    cs = containers()
    api, bridge = cs["api"], cs["bridge"]
    ray_nodes = [cs["ray-head"], cs["ray-worker"]]
    assert len({str(env_of(c)["RAY_AUTH_TOKEN"]) for c in [api, *ray_nodes]}) == 1  # one token for all
    assert env_of(api)["ROBOPOOL_RAY_ADDRESS"] == f"{ray_cluster()['metadata']['name']}-head-svc:6379"
    for c in (api, bridge):
        assert c["image"] == IMAGE
        if c["args"][0] in registered_commands():
            command_parses(c["args"])
    for c in (api, bridge):
        plain = {k: v for k, v in env_of(c).items() if isinstance(v, str)}
        check_settings(plain, monkeypatch)
        for key in [k for k in dict(os.environ) if k.startswith("ROBOPOOL_")]:
            monkeypatch.delenv(key)
    services = [d for d in docs if d["kind"] == "Service"]
    deployments = [d for d in docs if d["kind"] == "Deployment"]
    for svc in services:  # each Service selects exactly one Deployment's pods, on a named port
        (dep,) = [d for d in deployments if svc["spec"]["selector"].items() <= d["spec"]["template"]["metadata"]["labels"].items()]
        ports = {p["name"] for c in dep["spec"]["template"]["spec"]["containers"] for p in c.get("ports", [])}
        assert {p["targetPort"] for p in svc["spec"]["ports"]} <= ports
    assert env_of(bridge)["ROBOPOOL_ZENOH_CONNECT"] == "tcp/robopool-zenoh:7447"
    assert env_of(bridge)["ROBOPOOL_BRIDGE_PLANNER"] == "http://robopool-api"
    pvc = {d["metadata"]["name"] for d in docs if d["kind"] == "PersistentVolumeClaim"}
    api_dep = next(d for d in deployments if d["metadata"]["name"] == "robopool-api")
    assert api_dep["spec"]["replicas"] == 1 and api_dep["spec"]["strategy"]["type"] == "Recreate"  # one SQLite writer
    claims = {v["persistentVolumeClaim"]["claimName"] for v in api_dep["spec"]["template"]["spec"]["volumes"]}
    assert claims <= pvc


def test_kustomization_lists_every_manifest() -> None:
    kustomization = yaml.safe_load((K8S / "kustomization.yaml").read_text())
    manifests = {p.name for p in K8S.glob("*.yaml")} - {"kustomization.yaml"}
    assert set(kustomization["resources"]) == manifests


# ---------------------------------------------------------------- Dockerfile


def dockerfile() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) with continuation lines joined and comments dropped."""
    text = re.sub(r"\\\n", " ", (ROOT / "Dockerfile").read_text())
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            word, _, rest = line.partition(" ")
            out.append((word.upper(), rest.strip()))
    return out


def test_dockerfile_builds_the_package_it_declares() -> None:
    steps = dockerfile()
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    (base,) = [a for i, a in steps if i == "FROM"]
    version = re.fullmatch(r"python:(\d+)\.(\d+)-slim", base)
    assert version and (int(version[1]), int(version[2])) >= (3, 11)
    copied = []
    for instruction, args in steps:
        if instruction == "COPY":
            *sources, _dest = shlex.split(args)
            for src in sources:
                assert (ROOT / src).exists(), f"COPY {src}: no such file"
                copied.append(src)
    packages = {p.rstrip("*") for p in pyproject["tool"]["setuptools"]["packages"]["find"]["include"]}
    assert packages <= set(copied), "every package of pyproject.toml goes into the image"
    assert "pyproject.toml" in copied and pyproject["project"]["readme"] in copied
    entrypoint = next(a for i, a in steps if i == "ENTRYPOINT")
    cmd = next(a for i, a in steps if i == "CMD")
    program = yaml.safe_load(entrypoint)
    assert program == ["robopool"] and "robopool" in pyproject["project"]["scripts"]
    command_parses(yaml.safe_load(cmd))
    user = next(a for i, a in steps if i == "USER")
    assert user not in ("root", "0")
    env = " ".join(a for i, a in steps if i == "ENV")
    assert "ROBOPOOL_HOST=0.0.0.0" in env and "ROBOPOOL_DATA_DIR=/data" in env
