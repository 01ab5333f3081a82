# fossen_remus100 - a REMUS 100 the project did not write, for retargeting tests
"""Fossen's REMUS 100 (PythonVehicleSimulator ``vehicles/remus100.py``), ported.

The equations are those of T. I. Fossen's Python Vehicle Simulator
(https://github.com/cybergalactic/PythonVehicleSimulator, commit c717e073),
``src/python_vehicle_simulator/vehicles/remus100.py`` with the helpers of
``lib/gnc.py`` it calls, rewritten here from their equations as a pure state
derivative (:mod:`fossen_remus100.model`) behind AuvPlant's interface
(``fossen_remus100_fmu.py``).  The original is distributed under the MIT
licence; its notice is in ``LICENSE`` beside this file and below.

    MIT License (as printed in PythonVehicleSimulator's LICENSE; author
    Thor I. Fossen)

    Copyright (c) 2018 The Python Packaging Authority

    Permission is hereby granted, free of charge, to any person obtaining a copy
    of this software and associated documentation files (the "Software"), to deal
    in the Software without restriction, including without limitation the rights
    to use, copy, modify, merge, publish, distribute, sublicense, and/or sell
    copies of the Software, and to permit persons to whom the Software is
    furnished to do so, subject to the following conditions:

    The above copyright notice and this permission notice shall be included in all
    copies or substantial portions of the Software.

    THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR
    IMPLIED, INCLUDING BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY,
    FITNESS FOR A PARTICULAR PURPOSE AND NONINFRINGEMENT. IN NO EVENT SHALL THE
    AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM, DAMAGES OR OTHER
    LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM,
    OUT OF OR IN CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS IN THE
    SOFTWARE.
"""
