"""`sedof run` MCAP files read with the official Python `mcap` reader (protobuf through
`mcap-protobuf-support`, JSON through a `mcap` decoder factory over json.loads): every
sampled value equals the CLI's CSV of the same run to the last bit (and, for the two
quantities the CSV leaves out, the Run's columns), in both encodings, and
the events equal the Run's. (This closes the point of issue 17 that asked for a check by
an independent reader.)"""

import json
import math

import numpy as np
import pytest
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory

import sedof
from conftest import read_csv, same_bits

SAMPLED = ["/muscle/state", "/muscle/forces", "/muscle/energy", "/protocol"]


class JsonDecoderFactory(McapDecoderFactory):
    """Decodes JSON messages (mcap ships the interface; the decoding is json.loads)."""

    def decoder_for(self, message_encoding, schema):
        if message_encoding != "json":
            return None
        return lambda data: json.loads(data)


def messages(path):
    """{topic: [dict of the message's fields]} in log order; a field a message leaves out
    (undefined at that sample) is missing from its dict."""
    out = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[ProtobufDecoderFactory(), JsonDecoderFactory()])
        for _schema, channel, _message, decoded in reader.iter_decoded_messages(log_time_order=True):
            if isinstance(decoded, dict):
                fields = dict(decoded)
            else:
                fields = {}
                for fd in decoded.DESCRIPTOR.fields:
                    if fd.has_presence and not decoded.HasField(fd.name):
                        continue
                    fields[fd.name] = getattr(decoded, fd.name)
            out.setdefault(channel.topic, []).append(fields)
    return out


@pytest.mark.parametrize("encoding", ["protobuf", "json"])
def test_every_sampled_value_equals_the_csv_to_the_last_bit(quick_release_files, encoding):
    csv = read_csv(quick_release_files["csv"])
    run = sedof.run("quick-release")
    # What the CSV leaves out (a_m, f_m0, load_velocity) is compared with the Run's columns.
    csv.update({c: run[c] for c in run.columns if c not in csv})
    rows = len(csv["t"])
    got = messages(quick_release_files[encoding])
    compared = 0
    for topic in SAMPLED:
        msgs = got[topic]
        assert len(msgs) == rows, topic
        names = [n for n in msgs[0] if n in csv] + [n for m in msgs for n in m if n in csv]
        for name in dict.fromkeys(names):
            values = np.array([m.get(name, math.nan) for m in msgs], dtype=np.float64)
            assert same_bits(values, csv[name]), f"{topic}.{name} ({encoding})"
            compared += 1
        # The only field that is no column is the protocol's mode (a word).
        extra = {n for m in msgs for n in m if n not in csv}
        assert extra <= {"mode"}, extra
    assert compared >= len(csv), "every column is in some channel"


@pytest.mark.parametrize("encoding", ["protobuf", "json"])
def test_events_and_steps_are_the_runs(quick_release_files, encoding):
    got = messages(quick_release_files[encoding])
    run = sedof.run("quick-release")
    events = [{k: e[k] for k in ("t", "kind", "jump", "work", "loss")} for e in got["/events"]]
    assert events == run.events
    steps = got["/solver/step"]
    assert len(steps) == run.summary["solver"]["steps"]
    assert all(s["t"] > 0 for s in steps)


def test_the_two_encodings_hold_the_same_values_also_outside_the_csv(quick_release_files):
    proto = messages(quick_release_files["protobuf"])
    js = messages(quick_release_files["json"])
    for topic in SAMPLED + ["/events", "/solver/step"]:
        a, b = proto[topic], js[topic]
        assert len(a) == len(b), topic
        for x, y in zip(a, b):
            assert x.keys() == y.keys(), topic
            for k in x:
                if isinstance(x[k], float):
                    assert same_bits(np.array([x[k]]), np.array([float(y[k])])), f"{topic}.{k}"
                else:
                    assert x[k] == y[k], f"{topic}.{k}"


@pytest.mark.parametrize("what", ["protobuf", "json", "csv"])
def test_read_mcap_gives_every_column_as_written(quick_release_files, what):
    back = sedof.read_mcap(quick_release_files[what])
    run = sedof.run("quick-release")
    csv = read_csv(quick_release_files["csv"])
    for name in csv:
        if name in back:
            assert same_bits(back[name], csv[name]), name
    if what != "csv":
        # q_h0 is a CSV-only column (the MCAP energy channel carries h0).
        assert set(csv) - set(back.columns) == {"q_h0"}
        # MCAP files also carry what the CSV leaves out.
        for name in ("a_m", "f_m0"):
            assert same_bits(back[name], run[name]), name
        assert back.events == run.events
        assert back.summary["encoding"] == what
        assert back.summary["metadata"]["scenario"]["name"] == "quick-release"
        assert back.summary["scenario"] == "quick-release"
    else:
        assert back.summary["source"] == "csv" and back.events == []
    assert dict(back.units)["f_m"] == "N"
    with pytest.raises(ValueError, match="read from a file"):
        back.write_mcap("x.mcap")


def test_read_mcap_of_a_python_written_file_round_trips(tmp_path):
    run = sedof.run(sedof.Scenario.load("length-steps"), rate=500)
    run.write_mcap(tmp_path / "ls.mcap")
    back = sedof.read_mcap(tmp_path / "ls.mcap")
    for name in back.columns:
        assert same_bits(back[name], run[name]), name
    assert back.events == run.events and len(back.events) > 0


def test_read_mcap_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        sedof.read_mcap(tmp_path / "missing.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not a file of sedof")
    with pytest.raises(ValueError, match="not a sedof output file"):
        sedof.read_mcap(junk)
