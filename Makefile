# The two set-up commands of the README: `make demo` (main job) and `make test`.
.PHONY: demo test venv package clean

demo:
	tools/venv.sh 313
	.venv/bin/python tools/demo.py

test:
	tools/test.sh

venv:
	tools/venv.sh 313
	tools/venv.sh 311

clean:
	rm -rf out dist build
