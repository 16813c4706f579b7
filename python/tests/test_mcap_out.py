"""`attitude run LOG -o est.mcap` read back with an independent reader: the `mcap` package and
`mcap-ros2-support`, which decodes `sensor_msgs/Imu` from the schema text in the file (not from
the project's structs). The orientation is the CLI's CSV estimate bit for bit, the rates and
specific force the log's samples, the covariance the documented mapping of the σ columns
(diag(σ_tilt²/2, σ_tilt²/2, σ_heading²) in rad²; −1 in element 0 without a σ), and the flight
log's own IMU and reference attitude are in the same file (docs/cli.md, "MCAP output")."""

import json

import numpy as np

import attitude
from conftest import read_cli_csv, run_cli
from test_flight_logs import log_path

import mcap.reader as mcap_reader
from mcap_ros2.decoder import DecoderFactory


def read_mcap(path):
    """Per topic: (log_time, schema name, decoded message or JSON dict), in the file's order."""
    out, decoders, factory = {}, {}, DecoderFactory()
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding == "cdr":
                assert schema.encoding == "ros2msg"
                if schema.id not in decoders:
                    decoders[schema.id] = factory.decoder_for("cdr", schema)
                decoded = decoders[schema.id](message.data)
            else:
                assert channel.message_encoding == "json"
                decoded = json.loads(message.data)
            out.setdefault(channel.topic, []).append((message.log_time, schema.name, decoded))
    return out


def test_ulog_estimate_input_covariance_and_onboard_attitude(cli, tmp_path):
    log = log_path("px4", "sample.ulg")
    est_csv, est_mcap = tmp_path / "est.csv", tmp_path / "est.mcap"
    run_cli(cli, "run", log, "-o", est_csv)
    run_cli(cli, "run", log, "-o", est_mcap)
    c = read_cli_csv(est_csv)
    d = attitude.read_log(log)
    m = read_mcap(est_mcap)
    assert set(m) == {"/attitude/imu", "/attitude/transform", "/attitude/estimate", "/log/imu", "/log/reference"}
    ours = m["/attitude/imu"]
    n = len(c["t"])
    assert len(ours) == n == len(d["t"]) and len(m["/attitude/estimate"]) == n
    assert {s for _, s, _ in ours} == {"sensor_msgs/msg/Imu"}
    q = np.array([[x.orientation.w, x.orientation.x, x.orientation.y, x.orientation.z] for _, _, x in ours])
    assert np.array_equal(q, np.column_stack([c["q_w"], c["q_x"], c["q_y"], c["q_z"]])), "bit for bit"
    gyr = np.array([[x.angular_velocity.x, x.angular_velocity.y, x.angular_velocity.z] for _, _, x in ours])
    acc = np.array([[x.linear_acceleration.x, x.linear_acceleration.y, x.linear_acceleration.z] for _, _, x in ours])
    assert np.array_equal(gyr, d["gyr"]) and np.array_equal(acc, d["acc"])
    cov = np.array([list(x.orientation_covariance) for _, _, x in ours])
    st, sh = np.radians(c["sigma_tilt_deg"]), np.radians(c["sigma_heading_deg"])
    assert np.all(st > 0) and np.all(sh > 0)
    assert np.allclose(cov[:, 0], st**2 / 2, rtol=1e-12, atol=0)
    assert np.array_equal(cov[:, 4], cov[:, 0])
    assert np.allclose(cov[:, 8], sh**2, rtol=1e-12, atol=0)
    assert np.all(cov[:, [1, 2, 3, 5, 6, 7]] == 0)
    stamps = np.array([x.header.stamp.sec + x.header.stamp.nanosec * 1e-9 for _, _, x in ours])
    assert np.allclose(stamps, c["t"], rtol=0, atol=1e-9)
    # The 3D panel's transform: the same attitude, enu → body.
    tf = m["/attitude/transform"]
    assert len(tf) == n and all(j["parent_frame_id"] == "enu" and j["child_frame_id"] == "body" for _, _, j in tf)
    assert np.array_equal([[j["rotation"][k] for k in "wxyz"] for _, _, j in tf], q)
    # The log's own IMU (no orientation: −1) and its onboard attitude, beside ours.
    own = m["/log/imu"]
    assert len(own) == len(d["t"]) and all(x.orientation_covariance[0] == -1 for _, _, x in own)
    assert np.array_equal([[x.angular_velocity.x, x.angular_velocity.y, x.angular_velocity.z] for _, _, x in own], d["gyr"])
    ref = m["/log/reference"]
    assert len(ref) == len(d["quat_t"]) and all(j["child_frame_id"] == "body_reference" for _, _, j in ref)
    assert np.array_equal([[j["rotation"][k] for k in "wxyz"] for _, _, j in ref], d["quat_ref"])
    times = [t for msgs in m.values() for t, _, _ in msgs]
    assert len(times) == 3 * n + len(own) + len(ref)
    # Written in time order (a player needs no sort).
    with open(est_mcap, "rb") as f:
        order = [msg.log_time for _, _, msg in mcap_reader.make_reader(f).iter_messages(log_time_order=False)]
    assert order == sorted(order)


def test_no_sigma_is_minus_one_and_csv_input_has_no_log_channels(cli, tmp_path):
    log = tmp_path / "car.csv"
    run_cli(cli, "simulate", "flight", "--vehicle", "car", "--duration-s", "2", "-o", log)
    out = tmp_path / "est.bin"
    run_cli(cli, "run", log, "-f", "mahony", "--nav", "ned", "--format", "mcap", "-o", out)
    m = read_mcap(out)
    assert set(m) == {"/attitude/imu", "/attitude/transform", "/attitude/estimate"}
    for _, _, x in m["/attitude/imu"]:
        assert list(x.orientation_covariance) == [-1.0] + [0.0] * 8
    assert all(j["parent_frame_id"] == "ned" for _, _, j in m["/attitude/transform"])
    assert all(j["sigma_tilt_deg"] is None and j["sigma_heading_deg"] is None for _, _, j in m["/attitude/estimate"])
