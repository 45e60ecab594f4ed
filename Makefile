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

# Per-platform extension zips in dist/ (Blender's blender_ext.py build + validate, from the
# bpy wheel); wheels are downloaded into the git-ignored wheels/ (WHEELS=dir to cache elsewhere).
WHEELS ?= wheels
package:
	tools/venv.sh 313
	.venv/bin/python tools/package.py --wheel-dir $(WHEELS)

clean:
	rm -rf out dist build
