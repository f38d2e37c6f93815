"""Drives the simulated Nanonis with the vendor's own client (`nanonis_spm`, SPECS Zurich)
and prints what it read as one JSON object. Usage: nanonis_client.py HOST PORT X Y."""

import json
import socket
import sys

import nanonis_spm


def values(reply):
    """The return values of a vendor-client call, after checking it reported no error."""
    error, _, variables = reply
    if error:
        raise SystemExit(f"unexpected error reply: {error}")
    return variables


def main():
    host, port, x, y = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
    conn = socket.create_connection((host, port), timeout=30)
    nanonis = nanonis_spm.Nanonis(conn)
    out = {}
    out["names"] = values(nanonis.Signals_NamesGet())[2]
    values(nanonis.Util_AcqPeriodSet(1e-3))
    values(nanonis.FolMe_XYPosSet(x, y, 1))
    out["xy"] = values(nanonis.FolMe_XYPosGet(1))
    out["z"] = values(nanonis.ZCtrl_ZPosGet())[0]
    n, vals = values(nanonis.Signals_ValsGet([0, 30, 31, 32], 0))
    out["vals"] = [v[0] for v in vals]
    out["val_z"] = values(nanonis.Signals_ValGet(32, 0))[0]
    setpoint = values(nanonis.ZCtrl_SetpntGet())[0]
    out["setpoint"] = setpoint
    values(nanonis.ZCtrl_SetpntSet(setpoint))
    out["setpoint_refusal"] = nanonis.ZCtrl_SetpntSet(2 * setpoint)[0]
    out["zpos_refusal_off"] = nanonis.ZCtrl_ZPosSet(out["z"])[0]
    values(nanonis.ZCtrl_OnOffSet(1))
    out["on"] = values(nanonis.ZCtrl_OnOffGet())[0]
    out["zpos_refusal_on"] = nanonis.ZCtrl_ZPosSet(out["z"])[0]
    # a local scan of 32 pixels x 8 lines over 1 um x 0.25 um around the tip, 1 ms per pixel
    values(nanonis.Scan_FrameSet(x, y, 1e-6, 0.25e-6, 0.0))
    values(nanonis.Scan_BufferSet([32], 32, 8))
    values(nanonis.Scan_SpeedSet(1e-6 / 0.032, 1e-6 / 0.032, 0.032, 0.032, 2, 1.0))
    values(nanonis.Scan_Action(0, 1))
    timed_out, _, _ = values(nanonis.Scan_WaitEndOfScan(10000))
    out["timed_out"] = timed_out
    _, name, rows, cols, data, _ = values(nanonis.Scan_FrameDataGrab(32, 1))
    out["frame"] = {"name": name, "rows": rows, "cols": cols, "data": data.tolist()}
    values(nanonis.ZCtrl_OnOffSet(0))
    out["unknown"] = nanonis.quickSend("Foo.Bar", [], [], [])[0]
    nanonis.close()
    print(json.dumps(out))


main()
