"""The native flavour of the obbcpg FMUs: the models in C behind one FMI 2.0 and one FMI 3.0
co-simulation wrapper (`wrappers/`), the model maths they call (`models/`), generated headers
and modelDescription.xml files from each FMU's declaration (`codegen`), and the build with
the system C compiler (`build`). CONTRACT.md is what a native model implements."""
