#!/usr/bin/env python3
"""Writes the seed corpora and dictionaries of the fuzz targets (tests/fuzz/) from the shipped files.

    scripts/make_fuzz_corpus.py            # rewrites tests/fuzz/corpus/ and tests/fuzz/dictionaries/

Seeds are small, valid inputs (tests/fuzz/fuzz_regression_test.cc checks that every seed is
accepted), derived deterministically from data/exid_synthetic/ and configs/:
  lanelet2_map/         the synthetic on-ramp map with each way cut down to its first, middle and
                        last node (same lanelets, topology and tags), and two excerpts of it
  exid_recording_meta/  the shipped XX_recordingMeta.csv files
  exid_tracks_meta/     the shipped XX_tracksMeta.csv files
  exid_tracks/          per recording: recordingMeta, then a tracksMeta and a tracks.csv cut down
                        to the first rows of a few tracks (~50 rows, consistent with each other),
                        separated by "===" lines (the exid_tracks input format, fuzz_inputs.h)
  scenario_yaml/        configs/scenarios/*.yaml
  experiment_config/    the committed configs/*.yaml, and a one-planner variant of paper.yaml
Dictionaries hold the CSV column names, the OSM element/attribute/tag vocabulary and the YAML keys.
Standard library only; run it from anywhere.
"""

import pathlib
import re
import subprocess
import xml.etree.ElementTree as ET

ROOT = pathlib.Path(__file__).resolve().parent.parent
DATA = ROOT / "data" / "exid_synthetic"
MAP = DATA / "maps" / "lanelet2" / "7_synthetic_onramp" / "location7.osm"
OUT = ROOT / "tests" / "fuzz"
SEPARATOR = "\n===\n"  # fuzz_inputs.h kSectionSeparator
TRACKS_PER_SEED = 4
ROWS_PER_TRACK = 12


def write(path: pathlib.Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8", newline="\n")


def clear(folder: pathlib.Path) -> None:
    if folder.is_dir():
        for f in folder.iterdir():
            f.unlink()


# ---- lanelet2 -------------------------------------------------------------------------------

def osm_text(root: ET.Element, relations: list, keep_nodes) -> str:
    """An OSM document with `relations`, the ways they use and those ways' kept nodes."""
    ways = {w.get("id"): w for w in root.iter("way")}
    nodes = {n.get("id"): n for n in root.iter("node")}
    used_ways = []
    for r in relations:
        for m in r.iter("member"):
            if m.get("type") == "way" and m.get("ref") not in used_ways:
                used_ways.append(m.get("ref"))
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', '<osm version="0.6" generator="fuzz seed">']
    way_lines = []
    node_ids = []
    for wid in sorted(used_ways, key=int):
        refs = [nd.get("ref") for nd in ways[wid].iter("nd")]
        refs = keep_nodes(refs)
        node_ids.extend(r for r in refs if r not in node_ids)
        way_lines.append(f'  <way id="{wid}">')
        way_lines.extend(f'    <nd ref="{r}"/>' for r in refs)
        way_lines.extend(f'    <tag k="{t.get("k")}" v="{t.get("v")}"/>' for t in ways[wid].iter("tag"))
        way_lines.append("  </way>")
    for nid in sorted(node_ids, key=int):
        n = nodes[nid]
        lines.append(f'  <node id="{nid}" lat="{n.get("lat")}" lon="{n.get("lon")}"/>')
    lines.extend(way_lines)
    for r in relations:
        lines.append(f'  <relation id="{r.get("id")}">')
        lines.extend(f'    <member type="{m.get("type")}" ref="{m.get("ref")}" role="{m.get("role")}"/>'
                     for m in r.iter("member"))
        lines.extend(f'    <tag k="{t.get("k")}" v="{t.get("v")}"/>' for t in r.iter("tag"))
        lines.append("  </relation>")
    lines.append("</osm>")
    return "\n".join(lines) + "\n"


def thin(refs):
    return [refs[0], refs[len(refs) // 2], refs[-1]] if len(refs) > 3 else refs


def lanelet2_seeds() -> dict:
    root = ET.parse(MAP).getroot()
    relations = [r for r in root.iter("relation")
                 if any(t.get("k") == "type" and t.get("v") == "lanelet" for t in r.iter("tag"))]
    onramp = [r for r in relations if any(t.get("k") == "onramp" for t in r.iter("tag"))]
    first_onramp = relations.index(onramp[0])
    return {
        "synthetic_onramp_thinned.osm": osm_text(root, relations, thin),
        "one_section.osm": osm_text(root, relations[:3], lambda refs: refs),
        "onramp_section.osm": osm_text(root, relations[first_onramp - 3:first_onramp + 4], thin),
    }


# ---- exiD CSV -------------------------------------------------------------------------------

def tracks_seed(prefix: str) -> str:
    recording_meta = (DATA / "data" / f"{prefix}_recordingMeta.csv").read_text()
    meta_lines = (DATA / "data" / f"{prefix}_tracksMeta.csv").read_text().splitlines()
    track_lines = (DATA / "data" / f"{prefix}_tracks.csv").read_text().splitlines()
    meta_header = meta_lines[0].split(",")
    header = track_lines[0].split(",")
    c_track, c_frame = header.index("trackId"), header.index("frame")
    kept, counts = [], {}
    for line in track_lines[1:]:
        cells = line.split(",")
        track = int(cells[c_track])
        if track not in counts and len(counts) == TRACKS_PER_SEED:
            continue
        if counts.get(track, 0) < ROWS_PER_TRACK:
            counts[track] = counts.get(track, 0) + 1
            kept.append(cells)
    frames = {}
    for cells in kept:
        frames.setdefault(int(cells[c_track]), []).append(int(cells[c_frame]))
    out_meta = [meta_lines[0]]
    for line in meta_lines[1:]:
        cells = line.split(",")
        track = int(cells[meta_header.index("trackId")])
        if track in frames:
            cells[meta_header.index("initialFrame")] = str(frames[track][0])
            cells[meta_header.index("finalFrame")] = str(frames[track][-1])
            cells[meta_header.index("numFrames")] = str(len(frames[track]))
            out_meta.append(",".join(cells))
    tracks = [track_lines[0]] + [",".join(c) for c in kept]
    return (recording_meta.rstrip("\n") + SEPARATOR + "\n".join(out_meta) + SEPARATOR +
            "\n".join(tracks) + "\n")


# ---- YAML -----------------------------------------------------------------------------------

def committed(paths):
    """The files of `paths` that git tracks (untracked work in progress is not a seed)."""
    try:
        listed = subprocess.run(["git", "-C", str(ROOT), "ls-files", "--", *map(str, paths)],
                                check=True, capture_output=True, text=True).stdout.split()
        return sorted(ROOT / p for p in listed)
    except (OSError, subprocess.CalledProcessError):
        return sorted(paths)


def yaml_keys(texts) -> set:
    keys = set()
    for text in texts:
        keys.update(re.findall(r"^\s*-?\s*([A-Za-z_][A-Za-z0-9_.]*):", text, re.M))
        keys.update(re.findall(r"[{,]\s*([A-Za-z_][A-Za-z0-9_.]*):", text))
    return keys


def dictionary(tokens) -> str:
    def quote(t):
        # libFuzzer's dictionary syntax: \\, \" and \xNN escapes.
        out = ""
        for byte in t.encode("latin-1"):
            c = chr(byte)
            if c in '\\"':
                out += "\\" + c
            elif 32 <= byte < 127:
                out += c
            else:
                out += f"\\x{byte:02X}"
        return '"' + out + '"'
    return "".join(f"{quote(t)}\n" for t in sorted(set(tokens)))


def main() -> None:
    corpus = OUT / "corpus"
    for name in ["lanelet2_map", "exid_recording_meta", "exid_tracks_meta", "exid_tracks",
                 "scenario_yaml", "experiment_config"]:
        clear(corpus / name)

    for name, text in lanelet2_seeds().items():
        write(corpus / "lanelet2_map" / name, text)
    prefixes = sorted(p.name.split("_")[0] for p in (DATA / "data").glob("*_recordingMeta.csv"))
    for prefix in prefixes:
        write(corpus / "exid_recording_meta" / f"{prefix}_recordingMeta.csv",
              (DATA / "data" / f"{prefix}_recordingMeta.csv").read_text())
        write(corpus / "exid_tracks_meta" / f"{prefix}_tracksMeta.csv",
              (DATA / "data" / f"{prefix}_tracksMeta.csv").read_text())
        write(corpus / "exid_tracks" / f"{prefix}_recording.txt", tracks_seed(prefix))

    scenario_files = committed(sorted((ROOT / "configs" / "scenarios").glob("*.yaml")))
    for f in scenario_files:
        write(corpus / "scenario_yaml" / f.name, f.read_text())
    config_files = committed(sorted((ROOT / "configs").glob("*.yaml")))
    for f in config_files:
        write(corpus / "experiment_config" / f.name, f.read_text())
    paper = (ROOT / "configs" / "paper.yaml").read_text()
    small = re.sub(r"planners:\n(.|\n)*", "planners:\n  - {name: idm_mobil, type: idm_mobil}\n", paper)
    small = small.replace("  - scenarios/scenario2.yaml\n  - scenarios/scenario3.yaml\n", "")
    write(corpus / "experiment_config" / "one_planner_one_scenario.yaml", small)

    # Dictionaries.
    csv_tokens = {",", ";", "\n", SEPARATOR, "nan", "inf", "-inf", "1e308", "-1", "0", ".0",
                  "\xef\xbb\xbf", "\r\n"}
    for prefix in prefixes:
        for kind in ["recordingMeta", "tracksMeta", "tracks"]:
            with open(DATA / "data" / f"{prefix}_{kind}.csv") as f:
                csv_tokens.update(f.readline().strip().split(","))
    csv_tokens.update(["odrRoadId", "odrSectionNo", "odrLaneId", "car", "truck", "van", "bus",
                       "trailer", "motorcycle", "bicycle", "pedestrian"])
    osm_tokens = {"<osm", "</osm>", "<node", "<way", "</way>", "<relation", "</relation>",
                  "<nd", "<member", "<tag", "/>", "id=", "lat=", "lon=", "ref=", "role=",
                  "type=", "k=", "v=", "action=\"delete\"", "version=\"0.6\"", "\"way\"",
                  "\"node\"", "\"relation\"", "\"left\"", "\"right\"", "<?xml version=\"1.0\"?>",
                  "regulatory_element", "multipolygon", "lane_change", "lane_change:left",
                  "lane_change:right", "dashed_solid", "solid_dashed", "solid_solid", "curbstone",
                  "km/h", "mph", "m/s", "-90", "90", "180", "nan", "1e308", "-1"}
    root = ET.parse(MAP).getroot()
    for element in root.iter():
        osm_tokens.add(element.tag)
        for tag in element.iter("tag"):
            osm_tokens.update([tag.get("k"), tag.get("v")])
    yaml_texts = [f.read_text() for f in scenario_files + config_files]
    yaml_tokens = yaml_keys(yaml_texts) | {": ", "- ", "{", "}", "[", "]", ".inf", "-.inf",
                                          ".nan", "null", "~", "true", "false", "&a", "*a",
                                          "<<", "!!str", "'", "\"", "#", "---", "...", "|", ">"}
    yaml_tokens.update(["replay", "reactive", "hybrid", "grid", "one_at_a_time", "human",
                        "idm_mobil", "pomdp_abt", "mpc", "ompl_sst", "../../data/exid_synthetic",
                        "scenarios/scenario1.yaml"])
    dicts = OUT / "dictionaries"
    write(dicts / "exid_csv.dict", dictionary(csv_tokens))
    write(dicts / "lanelet2_map.dict", dictionary(t for t in osm_tokens if t))
    write(dicts / "yaml_config.dict", dictionary(yaml_tokens))


if __name__ == "__main__":
    main()
