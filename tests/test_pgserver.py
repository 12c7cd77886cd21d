"""Where no PostgreSQL can be had, the PostgreSQL cases skip and say what to install (never a
silent pass); ``KNIT_STATION_REQUIRE_PG=1`` (``.ci/run``) turns that into a failure."""

from __future__ import annotations

import builtins

import pgserver


def test_no_server_binaries_name_the_package(monkeypatch):
    monkeypatch.setattr(pgserver.shutil, "which", lambda name: None)
    monkeypatch.setattr(pgserver.glob, "glob", lambda pattern: [])
    assert pgserver.find_binaries() is None
    assert "apt-get install postgresql" in pgserver.why_unavailable()


def test_no_driver_names_the_extra(monkeypatch):
    real = builtins.__import__

    def no_psycopg(name, *args, **kw):
        if name == "psycopg":
            raise ImportError(name)
        return real(name, *args, **kw)

    monkeypatch.setattr(builtins, "__import__", no_psycopg)
    assert "pip install -e '.[shop]'" in pgserver.why_unavailable()

