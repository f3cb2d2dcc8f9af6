;; Domain skeleton. The learned model is filled into the placeholders in braces:
;; the domain name, the type hierarchy, the predicates and the action schemas.
;; A placeholder stands alone on its line (except the name); what is filled in is
;; indented like the placeholder. Keep the parentheses balanced.
(define (domain {domain_name})
  (:requirements :strips :typing)
  (:types
    {types})
  (:predicates
    {predicates})
  {actions})
