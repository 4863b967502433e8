"""jobs/rollout-indexed-job.yaml against the Kubernetes API and the tool.

The manifest is validated by the `kubernetes` client's V1Job (the API
schema of batch/v1 as generated pydantic models): a field the models do not
have, a required field missing or a value of the wrong type is refused with
its path. Then the Indexed Job's fields are checked against each other,
and the container's command line is run by /bin/sh as the pod would run it
(the manifest's env, JOB_COMPLETION_INDEX of each completion), with the
tool's own parser checking the resulting argv through `twip rollout
--dry-run` (nothing run). jobs/Dockerfile is checked for what can be
checked without a container runtime: the same scripts as the README's
commands, the folder and tool the manifest uses.

    indexed_job_test.py TWIP SOURCE_DIR WORK_DIR
"""

import os
import shlex
import shutil
import subprocess
import sys
import unittest

import yaml
from kubernetes import client
from pydantic import ValidationError

TWIP, SOURCE, WORK = sys.argv[1:4]
MANIFEST = os.path.join(SOURCE, "jobs", "rollout-indexed-job.yaml")
DOCKERFILE = os.path.join(SOURCE, "jobs", "Dockerfile")

def load_job(data):
    """A V1Job from the manifest's mapping, validated by the client's models
    (pydantic): unknown fields forbidden, required fields and types checked,
    every error with its path."""
    return client.V1Job.model_validate(data)


class IndexedJobManifest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(MANIFEST) as f:
            cls.data = yaml.safe_load(f)
        cls.job = load_job(cls.data)

    def test_strict_reading_refuses_unknown_missing_and_mistyped_fields(self):
        def altered(change):
            bad = yaml.safe_load(yaml.safe_dump(self.data))
            change(bad["spec"], bad["spec"]["template"]["spec"]["containers"][0])
            return bad

        cases = [
            (lambda s, c: s.update(completionMod=s.pop("completionMode")),
             r"spec\.completionMod\n +Extra inputs are not permitted"),
            (lambda s, c: c.update(volumeMount=[]),
             r"spec\.template\.spec\.containers\.0\.volumeMount\n +Extra inputs are not permitted"),
            (lambda s, c: c.pop("name"), r"spec\.template\.spec\.containers\.0\.name\n +Field required"),
            (lambda s, c: s.update(completions="16"), r"spec\.completions\n +Input should be a valid integer"),
        ]
        for change, message in cases:
            with self.assertRaisesRegex(ValidationError, message):
                load_job(altered(change))

    def test_is_an_indexed_job_with_one_completion_per_shard(self):
        job = self.job
        self.assertEqual((job.api_version, job.kind), ("batch/v1", "Job"))
        spec = job.spec
        self.assertEqual(spec.completion_mode, "Indexed")
        container = spec.template.spec.containers[0]
        env = {e.name: e.value for e in container.env}
        self.assertEqual(spec.completions, int(env["SHARDS"]))
        self.assertEqual(spec.parallelism, spec.completions)
        # A failed or evicted pod is restarted on its index and resumes its shard.
        self.assertEqual(spec.template.spec.restart_policy, "OnFailure")
        self.assertGreaterEqual(spec.backoff_limit, spec.completions)
        # Every volume mounted is declared; results on a claim, the scenario from a ConfigMap.
        volumes = {v.name: v for v in spec.template.spec.volumes}
        for m in container.volume_mounts:
            self.assertIn(m.name, volumes)
        mounts = {m.mount_path: volumes[m.name] for m in container.volume_mounts}
        self.assertIsNotNone(mounts["/results"].persistent_volume_claim)
        self.assertIsNotNone(mounts["/config"].config_map)
        # The threads asked for are the CPUs requested.
        self.assertEqual(int(env["THREADS"]), int(container.resources.requests["cpu"]))

    def run_container_command(self, index):
        """The argv that the pod of completion `index` gives build/twip.

        /bin/sh runs the container's command and args with the manifest's
        env, as the kubelet would, in a working folder whose build/twip
        records its arguments. The pod's mounts /results and /config become
        folders of WORK (the only paths changed)."""
        job = self.job
        container = job.spec.template.spec.containers[0]
        root = os.path.join(WORK, f"pod_{index}")
        shutil.rmtree(root, ignore_errors=True)
        os.makedirs(os.path.join(root, "build"))
        recorder = os.path.join(root, "build", "twip")
        with open(recorder, "w") as f:
            f.write('#!/bin/sh\nfor a in "$@"; do printf "%s\\0" "$a"; done > "$(dirname "$0")/argv"\n')
        os.chmod(recorder, 0o755)

        def mapped(text):
            for mount in ("/results", "/config"):
                text = text.replace(mount, os.path.join(root, mount.strip("/")))
            return text

        env = {"PATH": os.environ["PATH"], "JOB_COMPLETION_INDEX": str(index)}
        env.update({e.name: mapped(e.value) for e in container.env})
        argv = [mapped(a) for a in container.command + container.args]
        self.assertEqual(container.working_dir, "/opt/twip-twin")
        subprocess.run(argv, env=env, cwd=root, check=True)
        with open(os.path.join(root, "build", "argv"), "rb") as f:
            args = [a.decode() for a in f.read().split(b"\0")[:-1]]
        return root, env, args

    def test_container_command_is_one_the_tool_accepts(self):
        shards = int(next(e.value for e in self.job.spec.template.spec.containers[0].env if e.name == "SHARDS"))
        outs = set()
        for index in (0, shards - 1):
            root, env, args = self.run_container_command(index)
            self.assertEqual(args[0], "rollout")
            opts = dict(zip(args[1::2], args[2::2]))
            self.assertEqual(opts["--shard"], f"{index}/{shards}")
            self.assertEqual(opts["--out"], os.path.join(env["OUT"], f"shard_{index}"))
            self.assertTrue(os.path.isdir(env["OUT"]), "the command creates the batch folder")
            outs.add(opts["--out"])
            # The ConfigMap of the manifest's comment: the scenario file it is made from.
            scenario = opts["--scenario"]
            os.makedirs(os.path.dirname(scenario), exist_ok=True)
            shutil.copy(os.path.join(SOURCE, "scenarios", "setpoint_0p3m.json"), scenario)
            check = subprocess.run([TWIP] + args + ["--dry-run"], capture_output=True, text=True)
            self.assertEqual(check.returncode, 0, check.stderr)
            runs = len(range(index, int(env["COUNT"]), shards))
            self.assertIn(f"shard {index}/{shards} of {env['COUNT']} runs", check.stdout)
            self.assertIn(f": {runs} runs,", check.stdout)
            self.assertFalse(os.path.exists(opts["--out"]), "a dry run writes nothing")
        self.assertEqual(len(outs), 2, "each completion index has its own shard folder")

    def test_dry_run_refuses_what_the_tool_refuses(self):
        # The check above means something: the same parser refuses a bad shard.
        check = subprocess.run([TWIP, "rollout", "--scenario", os.path.join(SOURCE, "scenarios", "setpoint_0p3m.json"),
                                "--count", "10", "--shard", "16/16", "--out", os.path.join(WORK, "x"), "--dry-run"],
                               capture_output=True, text=True)
        self.assertEqual(check.returncode, 1)
        self.assertIn("--shard", check.stderr)


class Dockerfile(unittest.TestCase):
    """What a container runtime is not needed for (docs/rollout.md)."""

    @classmethod
    def setUpClass(cls):
        with open(DOCKERFILE) as f:
            text = f.read().replace("\\\n", " ")
        cls.instructions = [shlex.split(line, comments=True) for line in text.splitlines()
                            if line.strip() and not line.lstrip().startswith("#")]

    def words(self, name):
        return [i[1:] for i in self.instructions if i and i[0].upper() == name]

    def test_builds_with_the_readme_scripts_on_debian_12(self):
        self.assertEqual(self.words("FROM"), [["debian:12"]])
        run = " ".join(" ".join(w) for w in self.words("RUN"))
        # scripts/test.sh and scripts/demo.sh: bootstrap, then build; the same two here, in that order.
        self.assertRegex(run, r"scripts/bootstrap\.sh .*&& scripts/build\.sh")
        for script in ("scripts/bootstrap.sh", "scripts/build.sh"):
            self.assertTrue(os.access(os.path.join(SOURCE, script), os.X_OK), script)
        with open(os.path.join(SOURCE, "scripts", "test.sh")) as f:
            test_sh = f.read()
        self.assertIn('"$here/scripts/bootstrap.sh"', test_sh)
        self.assertIn('"$here/scripts/build.sh"', test_sh)

    def test_image_layout_is_the_manifests(self):
        with open(MANIFEST) as f:
            container = yaml.safe_load(f)["spec"]["template"]["spec"]["containers"][0]
        self.assertEqual(self.words("WORKDIR"), [[container["workingDir"]]])
        self.assertEqual(self.words("COPY"), [[".", container["workingDir"]]])
        # build/twip is where scripts/build.sh puts the tool (its default build folder).
        with open(os.path.join(SOURCE, "scripts", "build.sh")) as f:
            self.assertIn("$here/build", f.read())
        # A checkout's build trees and .venv stay out of the build context.
        with open(os.path.join(SOURCE, ".dockerignore")) as f:
            ignored = f.read().split()
        for entry in ("build*/", ".venv/", "out/"):
            self.assertIn(entry, ignored)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
