"""Jinja2 input templates, one folder per external engine (shipped as workbench.templates)."""
