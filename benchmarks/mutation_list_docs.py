# ruff: noqa: E501  (the mutations quote lines of the code exactly, indentation included)
"""The documentation's mutations: each weakens the tie between a page and the code it
describes, and the docs' tests must fail (tests/test_docs.py, test_docs_reference.py,
test_readme.py).  Each entry is a ``mutation_list.Mutation``'s fields: name, path, old
text (found exactly once), new text, the tests that must fail.  ``mutation_list`` adds
them to ``MUTATIONS``."""

DOCS_MUTATIONS = [
    ("a scenario key the reference lists refused by the parser (ik_branch)",
             "aubo_env/scenario/scenario.py",
             '                 "ik_branch", "obstacles", "link_radius", "tool", "limits")\n',
             '                 "obstacles", "link_radius", "tool", "limits")\n',
             ("tests/test_docs_reference.py::test_the_scenario_tables_list_exactly_the_keys_the_parser_takes",)),
    ("a cycle point key the reference lacks accepted by the parser", "aubo_env/cycle/cycle.py",
             '              "ik_branch", "name", "events", *ZONE_KEYS)\n',
             '              "ik_branch", "name", "events", *ZONE_KEYS, "speed")\n',
             ("tests/test_docs_reference.py::test_the_cycle_tables_list_exactly_the_keys_the_parser_takes",)),
    ("an obstacle key the reference lacks accepted by the parser", "aubo_env/geometry/obstacles.py",
             '    "plane": ("type", "point", "normal"),\n',
             '    "plane": ("type", "point", "normal", "offset"),\n',
             ("tests/test_docs_reference.py::test_the_obstacle_table_lists_each_kind_s_keys_as_the_parser_takes_them",)),
    ("result.json gains a key the output reference lacks", "optimizers/report/outputs.py",
             '        "cubic": cubic,\n',
             '        "cubic": cubic, "spline_kind": "clamped cubic",\n',
             ("tests/test_docs_reference.py::test_every_key_a_new_plan_writes_is_documented",)),
    ("a command-line default changed and the generated page not", "optimizers/app/parser.py",
             '    opt.add_argument("--seed", type=_whole(0), default=0, help="random seed: same seed, same result")\n',
             '    opt.add_argument("--seed", type=_whole(0), default=1, help="random seed: same seed, same result")\n',
             ("tests/test_docs_reference.py::test_the_command_line_page_is_generated_from_the_parser",)),
    ("the role converter rewrites strings the code uses, not only docstrings",
             "docs/_scripts/convert_roles.py",
             "        if kind == tokenize.COMMENT or (kind == tokenize.STRING and statement_start and i + 1 < len(tokens)\n",
             "        if kind == tokenize.COMMENT or (kind == tokenize.STRING and i + 1 < len(tokens)\n",
             ("tests/test_docs.py::test_convert_roles_writes_cross_references_for_documented_names_and_code_spans_else",)),
    ("a README result that its source does not hold", "README.md",
             "0.7001 s on each of 10 seeds", "0.7000 s on each of 10 seeds",
             ("tests/test_readme.py::test_each_result_is_in_its_committed_source",)),
    ("a code block's printed line taken as matching whatever it prints", "docs/_scripts/codeblocks.py",
             "    return re.fullmatch(regex, line.rstrip()) is not None\n",
             "    return True\n",
             ("tests/test_docs.py::test_the_block_checker_catches_a_wrong_print_a_missing_one_and_a_failure",)),
]
