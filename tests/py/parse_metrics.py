"""Parses an OpenMetrics exposition (stdin) with the Prometheus project's
own parser, which rejects what Prometheus would reject, and prints its
families as JSON: {name: {"type": ..., "samples": [[name, labels, value]]}}."""
import json
import sys

from prometheus_client.openmetrics.parser import text_string_to_metric_families

families = {}
for family in text_string_to_metric_families(sys.stdin.read()):
    families[family.name] = {
        "type": family.type,
        "samples": [[s.name, s.labels, s.value] for s in family.samples],
    }
json.dump(families, sys.stdout)
